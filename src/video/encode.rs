//! Frames to a video file: H.264 in MP4 (Cisco's OpenH264 encoder, built from source by
//! cargo, in an ISO-BMFF container written by the `mp4` crate) or an animated GIF (the
//! `gif` crate, one fixed 252-colour palette with ordered dithering). Written beside the
//! target as `.tmp` and renamed when complete.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use crate::error::Error;

/// The file formats, chosen by the path's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    Mp4,
    Gif,
}

impl Format {
    /// The format of `path` (`.mp4` or `.gif`, any case).
    pub fn of(path: &Path) -> Result<Format, Error> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("mp4") => Ok(Format::Mp4),
            Some("gif") => Ok(Format::Gif),
            _ => Err(Error::invalid(
                "video",
                format!("{}: the extension must be .mp4 or .gif", path.display()),
            )),
        }
    }

    /// Picture size (width, height in pixels): 640 × 360 for MP4; 480 × 270 for GIF,
    /// whose frames are stored nearly raw.
    pub fn size(self) -> (usize, usize) {
        match self {
            Format::Mp4 => (640, 360),
            Format::Gif => (480, 270),
        }
    }
}

/// The H.264 quantiser, fixed (no rate control, so no frame is ever skipped): OpenH264's
/// own fixed-quantiser default, which its I frames use, pinned for P frames too.
const MP4_QP: u8 = 26;
/// A key frame this often (frames), so that a player can seek.
const MP4_KEY_EVERY: u32 = 60;
/// Time units per second of the MP4 track (the usual 90 kHz of video).
const MP4_TIMESCALE: u32 = 90_000;
/// The one track's ID (the writer numbers tracks from 1).
const MP4_TRACK_ID: u32 = 1;
/// The `ftyp` box's minor version, as ffmpeg writes it for `isom`.
const MP4_MINOR_VERSION: u32 = 512;
/// H.264 NAL unit types: sequence and picture parameter sets (ITU-T H.264 Table 7-1),
/// and the bits of a NAL unit's first byte that hold its type.
const NAL_SPS: u8 = 7;
const NAL_PPS: u8 = 8;
const NAL_TYPE_MASK: u8 = 0x1f;
/// Browsers show GIF frames shorter than this (hundredths of a second) slower.
const GIF_MIN_DELAY_CS: f64 = 2.0;
/// Levels per channel of the GIF palette (6 · 7 · 6 = 252 colours; green, to which the
/// eye is most sensitive, gets the most).
const GIF_LEVELS: [usize; 3] = [6, 7, 6];
/// The 4 × 4 Bayer matrix of ordered dithering (thresholds 0..16).
const BAYER_4: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];

/// An open video file taking RGB frames of one size at one frame period.
pub struct VideoWriter {
    path: PathBuf,
    tmp: PathBuf,
    size: (usize, usize),
    frames: usize,
    /// None once finished; a writer dropped unfinished removes its `.tmp`.
    sink: Option<Sink>,
}

enum Sink {
    Mp4(Box<Mp4Sink>),
    Gif(Box<GifSink>),
}

/// GIF frames after the first hold only the rectangle that changed, its unchanged
/// pixels transparent over the previous frame (kept): a chase camera's sky and most of
/// its ground repeat, and repeated indices compress to almost nothing.
struct GifSink {
    encoder: gif::Encoder<BufWriter<File>>,
    /// Frame period in hundredths of a second.
    delay: u16,
    previous: Option<Vec<u8>>,
}

/// The MP4 container is started at the first frame, whose IDR picture brings the
/// parameter sets the track's `avcC` box holds; every frame is then one sample, written
/// as it comes (nothing is held but the sample tables).
struct Mp4Sink {
    encoder: openh264::encoder::Encoder,
    /// The file until the first frame, then the container around it.
    file: Option<BufWriter<File>>,
    writer: Option<mp4::Mp4Writer<BufWriter<File>>>,
    /// Frame period in track time units.
    duration: u32,
    frames: u64,
    /// The parameter sets the track was started with (one set serves the whole stream).
    sps: Option<Vec<u8>>,
    pps: Option<Vec<u8>>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::invalid("video", format!("{}: {e}", path.display()))
}

impl VideoWriter {
    /// Opens `path` for frames of `format.size()` shown `frame_s` seconds each.
    pub fn create(path: &Path, frame_s: f64) -> Result<Self, Error> {
        let format = Format::of(path)?;
        let size = format.size();
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".tmp");
        let tmp = PathBuf::from(tmp);
        let file = File::create(&tmp)
            .map(BufWriter::new)
            .map_err(|e| io(&tmp, format!("cannot create video: {e}")))?;
        let sink = match format {
            Format::Mp4 => Mp4Sink::new(file, frame_s).map(|s| Sink::Mp4(Box::new(s))),
            Format::Gif => GifSink::new(file, size, frame_s).map(|s| Sink::Gif(Box::new(s))),
        };
        let sink = sink.map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            io(path, e)
        })?;
        Ok(VideoWriter {
            path: path.to_path_buf(),
            tmp,
            size,
            frames: 0,
            sink: Some(sink),
        })
    }

    /// The picture size frames must have (width, height).
    pub fn size(&self) -> (usize, usize) {
        self.size
    }

    /// Where the finished file goes.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one frame: RGB rows top to bottom, [`VideoWriter::size`] pixels.
    pub fn push(&mut self, rgb: &[u8]) -> Result<(), Error> {
        let (w, h) = self.size;
        assert_eq!(rgb.len(), 3 * w * h, "frame of another size");
        let path = self.path.clone();
        match self
            .sink
            .as_mut()
            .expect("a writer takes frames until finished")
        {
            Sink::Mp4(s) => s.push(rgb, self.size).map_err(|e| io(&path, e))?,
            Sink::Gif(g) => g.push(rgb, (w, h)).map_err(|e| io(&path, e))?,
        }
        self.frames += 1;
        Ok(())
    }

    /// Finishes the file and moves it into place; returns the number of frames.
    pub fn finish(mut self) -> Result<usize, Error> {
        let (path, tmp) = (self.path.clone(), self.tmp.clone());
        let sink = self.sink.take().expect("finished once");
        let written = match sink {
            Sink::Mp4(s) => s.finish(),
            Sink::Gif(g) => g.encoder.into_inner().map_err(|e| e.to_string()),
        }
        .and_then(|file| file.into_inner().map_err(|e| e.error().to_string()))
        .and_then(|file| file.sync_all().map_err(|e| e.to_string()))
        .and_then(|()| std::fs::rename(&tmp, &path).map_err(|e| e.to_string()));
        if let Err(e) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(&path, e));
        }
        Ok(self.frames)
    }
}

impl Drop for VideoWriter {
    fn drop(&mut self) {
        if self.sink.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl Mp4Sink {
    fn new(file: BufWriter<File>, frame_s: f64) -> Result<Self, String> {
        use openh264::encoder::{
            EncoderConfig, FrameRate, IntraFramePeriod, QpRange, RateControlMode, VuiConfig,
        };
        let fps = 1.0 / frame_s;
        let config = EncoderConfig::new()
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .rate_control_mode(RateControlMode::Off)
            .qp(QpRange::new(MP4_QP, MP4_QP))
            .skip_frames(false)
            .intra_frame_period(IntraFramePeriod::from_num_frames(MP4_KEY_EVERY))
            // The RGB → YUV conversion below is BT.601 with limited range.
            .vui(VuiConfig::bt601())
            .num_threads(1);
        let api = openh264::OpenH264API::from_source();
        let encoder =
            openh264::encoder::Encoder::with_api_config(api, config).map_err(|e| e.to_string())?;
        Ok(Mp4Sink {
            encoder,
            file: Some(file),
            writer: None,
            duration: (frame_s * MP4_TIMESCALE as f64).round() as u32,
            frames: 0,
            sps: None,
            pps: None,
        })
    }

    /// Keeps a parameter set the first time it comes; a different one later cannot be
    /// signalled in the track's one `avcC` entry.
    fn parameter_set(slot: &mut Option<Vec<u8>>, nal: &[u8]) -> Result<(), String> {
        match slot {
            None => *slot = Some(nal.to_vec()),
            Some(kept) if kept.as_slice() == nal => {}
            Some(_) => return Err("the encoder changed its parameter sets mid-stream".into()),
        }
        Ok(())
    }

    /// Starts the container: the file type, the media data's header, the track.
    fn start(&mut self, size: (usize, usize)) -> Result<(), String> {
        let (Some(sps), Some(pps)) = (self.sps.clone(), self.pps.clone()) else {
            return Err("the first frame brought no parameter sets".into());
        };
        let config = mp4::Mp4Config {
            major_brand: str::parse("isom").expect("a FourCC"),
            minor_version: MP4_MINOR_VERSION,
            compatible_brands: ["isom", "iso2", "avc1", "mp41"]
                .map(|b| str::parse(b).expect("a FourCC"))
                .to_vec(),
            timescale: MP4_TIMESCALE,
        };
        let file = self
            .file
            .take()
            .expect("the file is there until the container starts");
        let mut w = mp4::Mp4Writer::write_start(file, &config).map_err(|e| e.to_string())?;
        let track = mp4::TrackConfig {
            track_type: mp4::TrackType::Video,
            timescale: MP4_TIMESCALE,
            language: "und".into(),
            media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
                width: size.0 as u16,
                height: size.1 as u16,
                seq_param_set: sps,
                pic_param_set: pps,
            }),
        };
        w.add_track(&track).map_err(|e| e.to_string())?;
        self.writer = Some(w);
        Ok(())
    }

    /// Encodes one frame; keeps its NAL units as one length-prefixed sample (AVCC), the
    /// parameter sets apart for the track's `avcC` box.
    fn push(&mut self, rgb: &[u8], size: (usize, usize)) -> Result<(), String> {
        use openh264::formats::{RgbSliceU8, YUVBuffer};
        let yuv = YUVBuffer::from_rgb8_source(RgbSliceU8::new(rgb, size));
        let stream = self.encoder.encode(&yuv).map_err(|e| e.to_string())?;
        // Only an IDR picture is a random access point (a sync sample).
        let key = stream.frame_type() == openh264::encoder::FrameType::IDR;
        let mut sample = Vec::new();
        for l in 0..stream.num_layers() {
            let layer = stream.layer(l).expect("layer index below num_layers");
            for n in 0..layer.nal_count() {
                let nal = strip_start_code(layer.nal_unit(n).expect("nal index below nal_count"));
                match nal.first().map(|b| b & NAL_TYPE_MASK) {
                    Some(NAL_SPS) => Self::parameter_set(&mut self.sps, nal)?,
                    Some(NAL_PPS) => Self::parameter_set(&mut self.pps, nal)?,
                    Some(_) => {
                        sample.extend_from_slice(&(nal.len() as u32).to_be_bytes());
                        sample.extend_from_slice(nal);
                    }
                    None => {}
                }
            }
        }
        if sample.is_empty() {
            return Err("the encoder skipped a frame".into());
        }
        if self.writer.is_none() {
            self.start(size)?;
        }
        let w = self.writer.as_mut().expect("started above");
        let s = mp4::Mp4Sample {
            start_time: self.frames * self.duration as u64,
            duration: self.duration,
            rendering_offset: 0,
            is_sync: key,
            bytes: sample.into(),
        };
        w.write_sample(MP4_TRACK_ID, &s)
            .map_err(|e| e.to_string())?;
        self.frames += 1;
        Ok(())
    }

    /// Writes the sample tables (`moov`) after the media data.
    fn finish(self) -> Result<BufWriter<File>, String> {
        let Some(mut w) = self.writer else {
            return Err("no frames were encoded".into());
        };
        w.write_end().map_err(|e| e.to_string())?;
        Ok(w.into_writer())
    }
}

impl GifSink {
    fn new(file: BufWriter<File>, size: (usize, usize), frame_s: f64) -> Result<Self, String> {
        let palette = gif_palette();
        let (w, h) = (size.0 as u16, size.1 as u16);
        let mut encoder = gif::Encoder::new(file, w, h, &palette).map_err(|e| e.to_string())?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        Ok(GifSink {
            encoder,
            // GIF delays are in hundredths of a second.
            delay: (frame_s * 100.0).round().max(GIF_MIN_DELAY_CS) as u16,
            previous: None,
        })
    }

    fn push(&mut self, rgb: &[u8], (w, h): (usize, usize)) -> Result<(), String> {
        let indices = gif_indices(rgb, w);
        let mut frame = gif::Frame {
            width: w as u16,
            height: h as u16,
            delay: self.delay,
            dispose: gif::DisposalMethod::Keep,
            ..gif::Frame::default()
        };
        match &self.previous {
            None => frame.buffer = std::borrow::Cow::Borrowed(&indices),
            Some(prev) => {
                // The changed rectangle (at least one pixel, so every frame is stored).
                let changed = |i: usize| indices[i] != prev[i];
                let rows: Vec<usize> = (0..h)
                    .filter(|&y| (0..w).any(|x| changed(y * w + x)))
                    .collect();
                let cols: Vec<usize> = (0..w)
                    .filter(|&x| rows.iter().any(|&y| changed(y * w + x)))
                    .collect();
                let (y0, y1) = (*rows.first().unwrap_or(&0), *rows.last().unwrap_or(&0));
                let (x0, x1) = (*cols.first().unwrap_or(&0), *cols.last().unwrap_or(&0));
                let mut sub = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
                for y in y0..=y1 {
                    for x in x0..=x1 {
                        let i = y * w + x;
                        sub.push(if changed(i) {
                            indices[i]
                        } else {
                            GIF_TRANSPARENT
                        });
                    }
                }
                frame.left = x0 as u16;
                frame.top = y0 as u16;
                frame.width = (x1 - x0 + 1) as u16;
                frame.height = (y1 - y0 + 1) as u16;
                frame.transparent = Some(GIF_TRANSPARENT);
                frame.buffer = std::borrow::Cow::Owned(sub);
            }
        }
        self.encoder
            .write_frame(&frame)
            .map_err(|e| e.to_string())?;
        drop(frame);
        self.previous = Some(indices);
        Ok(())
    }
}

/// A NAL unit without its Annex-B start code (00 00 01 or 00 00 00 01).
fn strip_start_code(nal: &[u8]) -> &[u8] {
    match nal {
        [0, 0, 0, 1, rest @ ..] | [0, 0, 1, rest @ ..] => rest,
        _ => nal,
    }
}

/// The palette index that marks a pixel unchanged from the previous frame (past the
/// 252 colours; the palette is padded to 256).
const GIF_TRANSPARENT: u8 = 255;

/// The GIF palette: every combination of [`GIF_LEVELS`] levels, red slowest, padded with
/// black to 256 entries.
fn gif_palette() -> Vec<u8> {
    let [lr, lg, lb] = GIF_LEVELS;
    let level = |i: usize, n: usize| ((i * 255) as f64 / (n - 1) as f64).round() as u8;
    let mut p = Vec::with_capacity(3 * lr * lg * lb);
    for r in 0..lr {
        for g in 0..lg {
            for b in 0..lb {
                p.extend_from_slice(&[level(r, lr), level(g, lg), level(b, lb)]);
            }
        }
    }
    p.resize(3 * 256, 0);
    p
}

/// Palette indices of an RGB frame `width` pixels wide, ordered-dithered.
fn gif_indices(rgb: &[u8], width: usize) -> Vec<u8> {
    let [lr, lg, lb] = GIF_LEVELS;
    let quant = |v: u8, n: usize, t: f32| -> usize {
        let step = 255.0 / (n - 1) as f32;
        ((v as f32 / step + t).floor() as usize).min(n - 1)
    };
    rgb.chunks_exact(3)
        .enumerate()
        .map(|(i, px)| {
            let (x, y) = (i % width, i / width);
            let t = (BAYER_4[y % 4][x % 4] as f32 + 0.5) / 16.0;
            let (r, g, b) = (
                quant(px[0], lr, t),
                quant(px[1], lg, t),
                quant(px[2], lb, t),
            );
            ((r * lg + g) * lb + b) as u8
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_levels_hit_black_white_and_a_dithered_grey_averages_right() {
        let p = gif_palette();
        assert_eq!(p.len(), 3 * 256);
        assert_eq!(&p[..3], &[0, 0, 0]);
        assert_eq!(&p[3 * 251..3 * 252], &[255, 255, 255]);
        assert!(gif_indices(&[255; 3], 1)[0] < GIF_TRANSPARENT);
        // A flat grey between two palette levels dithers to its own mean over a 4 × 4
        // tile (within one sixteenth of a step).
        let grey = 100u8;
        let rgb = vec![grey; 3 * 16 * 16];
        let idx = gif_indices(&rgb, 16);
        let mean_red: f64 =
            idx.iter().map(|&i| p[3 * i as usize] as f64).sum::<f64>() / idx.len() as f64;
        assert!(
            (mean_red - grey as f64).abs() < 51.0 / 16.0 + 1e-9,
            "{mean_red}"
        );
        // Exact levels stay exact.
        let idx = gif_indices(&[255, 0, 51], 1);
        assert_eq!(
            &p[3 * idx[0] as usize..3 * idx[0] as usize + 3],
            &[255, 0, 51]
        );
    }

    #[test]
    fn start_codes_are_stripped_of_either_length() {
        assert_eq!(strip_start_code(&[0, 0, 0, 1, 0x67, 1]), &[0x67, 1]);
        assert_eq!(strip_start_code(&[0, 0, 1, 0x68]), &[0x68]);
        assert_eq!(strip_start_code(&[0x65, 2]), &[0x65, 2]);
    }

    #[test]
    fn only_mp4_and_gif_paths_are_taken() {
        assert_eq!(Format::of(Path::new("a/B.MP4")).unwrap(), Format::Mp4);
        assert_eq!(Format::of(Path::new("x.gif")).unwrap(), Format::Gif);
        let e = Format::of(Path::new("x.avi")).unwrap_err().to_string();
        assert!(e.contains("x.avi") && e.contains(".mp4 or .gif"), "{e}");
    }
}
