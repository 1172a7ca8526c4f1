//! What a viewer is shown: every link's frame against the simulator's own forward
//! kinematics, the robot's geometry against its model, and a recorded MCAP log read back
//! with the mcap crate (schemas, channels, an atomic file).

use std::collections::{BTreeMap, BTreeSet};

use foxglove::messages::{FrameTransforms, SceneUpdate};
use nalgebra::{Isometry3, Point3, Quaternion, Translation3, UnitQuaternion};
use prost::Message;
use rhyloc::config::SimConfig;
use rhyloc::robot::{NUM_JOINTS, NUM_LEGS, RobotModel, Shape};
use rhyloc::sim::{Sim, Terrain, Vector};
use rhyloc::viz::frames::{LinkFrames, WORLD_FRAME};
use rhyloc::viz::recorder::Recorder;
use rhyloc::viz::{RobotView, scene};

fn model() -> RobotModel {
    rhyloc::robot::bundled().unwrap()
}

/// Each frame's pose in the world, composed from a message's parent → child transforms
/// the way a viewer composes them.
fn world_poses(tf: &FrameTransforms) -> BTreeMap<String, Isometry3<f64>> {
    let mut edges = BTreeMap::new();
    for t in &tf.transforms {
        let (p, r) = (t.translation.unwrap(), t.rotation.unwrap());
        let iso = Isometry3::from_parts(
            Translation3::new(p.x, p.y, p.z),
            UnitQuaternion::from_quaternion(Quaternion::new(r.w, r.x, r.y, r.z)),
        );
        let old = edges.insert(t.child_frame_id.clone(), (t.parent_frame_id.clone(), iso));
        assert!(old.is_none(), "{} has two parents", t.child_frame_id);
    }
    let resolve = |mut frame: String| {
        let mut pose = Isometry3::identity();
        while frame != WORLD_FRAME {
            let (parent, iso) = &edges[&frame];
            pose = iso * pose;
            frame = parent.clone();
        }
        pose
    };
    edges
        .keys()
        .map(|c| (c.clone(), resolve(c.clone())))
        .collect()
}

#[test]
fn link_frames_put_every_foot_where_the_simulator_has_it() {
    let m = model();
    let frames = LinkFrames::new(&m);
    let mut sim = Sim::new(&m, &SimConfig::default(), Terrain::Flat);
    let mut worst = 0.0f64;
    for k in 0..4 {
        let q: [f32; NUM_JOINTS] = std::array::from_fn(|j| {
            [0.0, -0.8, 1.6][j % 3] + 0.3 * ((k * 5 + j) as f32 * 1.7).sin()
        });
        sim.reset(
            Vector::new(0.3 * k as f32, -0.2, 0.0),
            0.7 * k as f32,
            &q,
            0.2,
        );
        // Let it fall and tumble a little, so the base is rolled and pitched.
        sim.step_n(150 * k);
        let s = sim.state();
        let tf = frames.transforms(s.time_s, &s);
        assert_eq!(tf.transforms.len(), frames.len());
        let poses = world_poses(&tf);
        let links: BTreeSet<&str> = std::iter::once(m.trunk.link.as_str())
            .chain(
                m.legs
                    .iter()
                    .flat_map(|l| l.bodies.iter().map(|b| b.link.as_str())),
            )
            .collect();
        assert_eq!(
            poses.keys().map(|k| k.as_str()).collect::<BTreeSet<_>>(),
            links
        );
        for l in 0..NUM_LEGS {
            let leg = &m.legs[l];
            let shank = &poses[&leg.bodies[2].link];
            let foot = shank * Point3::from(leg.foot.center_in_shank_m);
            let f = s.foot_pos_world_m[l];
            let want = Point3::new(f.x as f64, f.y as f64, f.z as f64);
            worst = worst.max((foot - want).norm());
            // The composed world poses (what the video draws) agree.
            let direct = frames.world_poses(&s)[LinkFrames::shank_index(l)];
            let foot = direct * Point3::from(leg.foot.center_in_shank_m);
            worst = worst.max((foot - want).norm());
        }
    }
    assert!(
        worst < 1e-4,
        "feet differ from the simulator's by {worst} m"
    );
}

#[test]
fn the_scene_draws_every_collision_shape_once_and_colours_the_feet_by_contact() {
    let m = model();
    let robot = scene::robot(&m, 0.5);
    assert_eq!(robot.entities.len(), 1 + 3 * NUM_LEGS);
    let shapes =
        |e: &foxglove::messages::SceneEntity| e.cubes.len() + e.spheres.len() + e.cylinders.len();
    let drawn: usize = robot.entities.iter().map(shapes).sum();
    // Capsules are a cylinder and two spheres; the foot spheres are drawn apart.
    let bodies = std::iter::once(&m.trunk).chain(m.legs.iter().flat_map(|l| l.bodies.iter()));
    let want: usize = bodies
        .flat_map(|b| b.colliders.iter())
        .map(|c| match c.shape {
            Shape::Capsule { .. } => 3,
            _ => 1,
        })
        .sum::<usize>()
        - NUM_LEGS;
    assert_eq!(drawn, want);
    for e in &robot.entities {
        assert!(
            e.frame_locked && e.id == format!("link/{}", e.frame_id),
            "{e:?}"
        );
    }
    let feet = scene::feet(&m, 0.5, [true, false, false, true]);
    let colours: Vec<_> = feet
        .entities
        .iter()
        .map(|e| e.spheres[0].color.unwrap())
        .collect();
    assert_eq!(colours[0], colours[3]);
    assert_eq!(colours[1], colours[2]);
    assert_ne!(colours[0], colours[1]);
    for (e, leg) in feet.entities.iter().zip(&m.legs) {
        let s = &e.spheres[0];
        assert_eq!(e.frame_id, leg.bodies[2].link);
        assert!((s.size.unwrap().x - 2.0 * leg.foot.radius_m).abs() < 1e-12);
        let p = s.pose.unwrap().position.unwrap();
        assert_eq!([p.x, p.y, p.z], leg.foot.center_in_shank_m);
    }
}

#[test]
fn a_recorded_log_reads_back_with_foxglove_schemas_and_is_written_atomically() {
    let dir = std::env::temp_dir().join(format!("rhyloc-viz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("view.mcap");
    let m = model();
    let cfg = SimConfig::default();
    let terrain = Terrain::new(rhyloc::config::TerrainKind::Hills, &cfg.terrain, 3);
    let mut sim = Sim::new(&m, &cfg, terrain.clone());
    let rec = Recorder::create(&path, &[("/note", "test.Note")]).unwrap();
    let mut view = RobotView::new(&rec, &m, &terrain, [0.0, 0.0], 0.0);
    let periods = 150;
    for k in 0..periods {
        sim.step_n(20);
        let s = sim.state();
        view.write(&rec, (k + 1) as f64 * 0.01, &s, [1.0, 0.0, 0.0], None);
    }
    rec.json("/note", periods as f64 * 0.01, &serde_json::json!({"k": 1}));
    assert!(!path.exists(), "the log appears only when finished");
    assert_eq!(rec.finish().unwrap(), Some(path.clone()));
    assert!(!dir.join("view.mcap.tmp").exists());

    let bytes = std::fs::read(&path).unwrap();
    let mut counts = BTreeMap::<String, usize>::new();
    let mut last = 0;
    for msg in mcap::MessageStream::new(&bytes).unwrap() {
        let msg = msg.unwrap();
        assert!(
            msg.log_time >= last,
            "time went back on {}",
            msg.channel.topic
        );
        last = msg.log_time;
        let schema = msg.channel.schema.as_ref().unwrap();
        let topic = msg.channel.topic.as_str();
        *counts.entry(topic.to_string()).or_default() += 1;
        if topic == "/note" {
            assert_eq!(
                (
                    msg.channel.message_encoding.as_str(),
                    schema.encoding.as_str()
                ),
                ("json", "jsonschema")
            );
            continue;
        }
        // Foxglove's protobuf schemas: the name Foxglove keys its panels on, and a
        // descriptor set that declares the message.
        assert_eq!(msg.channel.message_encoding, "protobuf");
        assert_eq!(schema.encoding, "protobuf");
        let fds = prost_types::FileDescriptorSet::decode(&schema.data[..]).unwrap();
        let short = schema.name.strip_prefix("foxglove.").unwrap();
        assert!(
            fds.file
                .iter()
                .any(|f| f.message_type.iter().any(|d| d.name() == short)),
            "{} not in its descriptor set",
            schema.name
        );
        match topic {
            "/tf" => {
                assert_eq!(schema.name, "foxglove.FrameTransforms");
                let tf = FrameTransforms::decode(&msg.data[..]).unwrap();
                assert_eq!(tf.transforms.len(), 1 + 3 * NUM_LEGS);
            }
            _ => {
                assert_eq!(schema.name, "foxglove.SceneUpdate");
                let s = SceneUpdate::decode(&msg.data[..]).unwrap();
                if topic == scene::TERRAIN_TOPIC {
                    let tri = &s.entities[0].triangles[0];
                    assert!(tri.indices.len() > 1000 && tri.points.len() > 500);
                }
            }
        }
    }
    // One transform message (one transform per link) per control period; the ground once.
    assert_eq!(counts["/tf"], periods);
    assert_eq!(counts[scene::FEET_TOPIC], periods);
    assert_eq!(counts[scene::VELOCITY_TOPIC], periods);
    assert_eq!(counts[scene::TERRAIN_TOPIC], 1);
    assert_eq!(
        counts[scene::ROBOT_TOPIC],
        2,
        "at 0.01 s and again 1 s later"
    );
    assert_eq!(counts["/note"], 1);
    std::fs::remove_dir_all(&dir).ok();
}

/// A Foxglove WebSocket client written here: the `foxglove.sdk.v1` subprotocol, JSON
/// `serverInfo` / `advertise` / `subscribe`, binary message frames (opcode 1, subscription
/// id u32, log time u64, payload; all little-endian), as the protocol's spec gives them.
#[test]
fn the_live_server_speaks_foxglove_websocket_to_a_client() {
    use tungstenite::client::IntoClientRequest;
    use tungstenite::{Message as Ws, stream::MaybeTlsStream};
    let m = model();
    let sinks = rhyloc::viz::recorder::Sinks {
        log: None,
        live: Some("127.0.0.1:0".into()),
    };
    let rec = std::sync::Arc::new(Recorder::open(&sinks, &[("/note", "test.Note")]).unwrap());
    let port = rec.live_port().unwrap();
    // A second server on the same address is refused in one line.
    let taken = rhyloc::viz::recorder::Sinks {
        log: None,
        live: Some(format!("127.0.0.1:{port}")),
    };
    let e = Recorder::open(&taken, &[]).err().unwrap().to_string();
    assert_eq!(e, format!("live: 127.0.0.1:{port}: the address is in use"));

    let mut req = format!("ws://127.0.0.1:{port}")
        .into_client_request()
        .unwrap();
    req.headers_mut()
        .insert("Sec-WebSocket-Protocol", "foxglove.sdk.v1".parse().unwrap());
    let (mut ws, response) = tungstenite::connect(req).unwrap();
    assert_eq!(
        response.headers()["Sec-WebSocket-Protocol"],
        "foxglove.sdk.v1"
    );
    if let MaybeTlsStream::Plain(s) = ws.get_mut() {
        s.set_read_timeout(Some(std::time::Duration::from_secs(20)))
            .unwrap();
    }
    let mut channels = BTreeMap::new(); // channel id → topic
    let mut server_info = None;
    let want: BTreeSet<&str> = rhyloc::viz::TOPICS
        .iter()
        .map(|(t, _)| *t)
        .chain(["/note"])
        .collect();
    while channels.len() < want.len() {
        let Ws::Text(text) = ws.read().unwrap() else {
            continue;
        };
        let v: serde_json::Value = serde_json::from_str(&text).unwrap();
        match v["op"].as_str() {
            Some("serverInfo") => server_info = Some(v),
            Some("advertise") => {
                for c in v["channels"].as_array().unwrap() {
                    let topic = c["topic"].as_str().unwrap().to_string();
                    let enc = c["encoding"].as_str().unwrap();
                    assert_eq!(enc, if topic == "/note" { "json" } else { "protobuf" });
                    channels.insert(c["id"].as_u64().unwrap(), topic);
                }
            }
            _ => {}
        }
    }
    let info = server_info.expect("serverInfo comes first");
    assert_eq!(info["name"], "rhyloc");
    assert_eq!(
        channels
            .values()
            .map(|t| t.as_str())
            .collect::<BTreeSet<_>>(),
        want
    );
    // Subscribe to every channel, subscription id = channel id + 100.
    let subs: Vec<_> = channels
        .keys()
        .map(|id| serde_json::json!({"id": id + 100, "channelId": id}))
        .collect();
    let sub = serde_json::json!({"op": "subscribe", "subscriptions": subs});
    ws.send(Ws::Text(sub.to_string().into())).unwrap();

    // The robot walks (falls, here) while the client listens.
    let writer = {
        let rec = rec.clone();
        std::thread::spawn(move || {
            let cfg = SimConfig::default();
            let mut sim = Sim::new(&m, &cfg, Terrain::Flat);
            let mut view = RobotView::new(&rec, &m, &Terrain::Flat, [0.0, 0.0], 0.0);
            for k in 0..1500 {
                sim.step_n(20);
                let t = (k + 1) as f64 * 0.01;
                view.write(&rec, t, &sim.state(), [1.0, 0.0, 0.0], None);
                rec.json("/note", t, &serde_json::json!({"k": k}));
                std::thread::sleep(std::time::Duration::from_millis(2));
            }
        })
    };
    let mut got = BTreeMap::<String, usize>::new();
    // Every channel, the ground too: sent before the client subscribed, it comes again
    // every few seconds to a live viewer.
    while got.len() < want.len() {
        let Ws::Binary(b) = ws.read().unwrap() else {
            continue;
        };
        assert_eq!(b[0], 0x01, "message data");
        let sub_id = u32::from_le_bytes(b[1..5].try_into().unwrap()) as u64;
        let log_time = u64::from_le_bytes(b[5..13].try_into().unwrap());
        let topic = channels[&(sub_id - 100)].clone();
        let payload = &b[13..];
        if topic == "/tf" {
            let tf = FrameTransforms::decode(payload).unwrap();
            assert_eq!(tf.transforms.len(), 1 + 3 * NUM_LEGS);
            assert!(log_time > 0 && log_time <= 15_000_000_000);
        }
        if topic == "/note" {
            let v: serde_json::Value = serde_json::from_slice(payload).unwrap();
            assert!(v["k"].is_u64());
        }
        *got.entry(topic).or_default() += 1;
    }
    writer.join().unwrap();
    drop(ws);
    let rec = std::sync::Arc::into_inner(rec).unwrap();
    assert_eq!(rec.finish().unwrap(), None, "no log asked for");
}

/// Renders `n` frames of the bundled robot dropped onto `terrain` (a frame every
/// [`rhyloc::video::FRAME_S`]), returning them and the states they show.
fn rendered(
    n: usize,
    size: (usize, usize),
    terrain: Terrain,
) -> (Vec<Vec<u8>>, Vec<rhyloc::sim::RobotState>) {
    let m = model();
    let cfg = SimConfig::default();
    let frame_s = rhyloc::video::FRAME_S;
    let steps = (frame_s / cfg.dt_s).round() as usize;
    let mut sim = Sim::new(&m, &cfg, terrain.clone());
    let q: [f32; NUM_JOINTS] = std::array::from_fn(|j| [0.0, -0.8, 1.6][j % 3]);
    sim.reset(Vector::new(0.0, 0.0, 0.0), 0.3, &q, 0.15);
    let mut r = rhyloc::video::Renderer::new(&m, terrain, size);
    let (mut frames, mut states) = (Vec::new(), Vec::new());
    for k in 0..n {
        let s = sim.state();
        let caption = rhyloc::video::scene::caption(k as f64 * frame_s, [1.0, 0.0, 0.0], &s);
        frames.push(r.frame(&s, frame_s, &caption).unwrap().to_vec());
        states.push(s);
        sim.step_n(steps);
    }
    (frames, states)
}

/// Pixels of the feet's in-contact green (lit or in shade).
fn contact_green(rgb: &[u8]) -> usize {
    rgb.chunks_exact(3)
        .filter(|p| p[1] > 80 && p[1] as i32 > 2 * p[0] as i32 && p[1] as i32 > 2 * p[2] as i32)
        .count()
}

#[test]
fn the_video_shows_the_feet_green_only_on_the_ground_and_the_hills_below_the_robot() {
    let (w, h) = (320, 180);
    let (frames, states) = rendered(25, (w, h), Terrain::Flat);
    assert!(
        states[0].foot_contact.iter().all(|c| !c),
        "dropped from 15 cm"
    );
    assert_eq!(contact_green(&frames[0]), 0);
    let last = states.last().unwrap();
    assert!(last.foot_contact.iter().all(|&c| c), "standing after 0.7 s");
    // Four feet of about 2 cm radius 1.5 m away: tens of pixels at this size.
    assert!(contact_green(frames.last().unwrap()) > 40);
    // On hills the bottom of the picture is ground (brown: more red than blue), not sky.
    let cfg = SimConfig::default();
    let hills = Terrain::new(rhyloc::config::TerrainKind::Hills, &cfg.terrain, 3);
    let (frames, _) = rendered(2, (w, h), hills);
    let i = 3 * ((h - 2) * w + w / 2);
    let px = &frames[1][i..i + 3];
    assert!(px[0] > px[2] + 15, "bottom centre {px:?}");
}

#[test]
fn an_mp4_decodes_to_the_frames_it_was_given_and_a_gif_to_their_palette_colours() {
    use rhyloc::video::encode::VideoWriter;
    let dir = std::env::temp_dir().join(format!("rhyloc-video-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // 130 frames (20 rendered, repeated): past two key-frame periods of 60.
    let total = 130;
    for name in ["v.mp4", "v.gif"] {
        let path = dir.join(name);
        let mut out = VideoWriter::create(&path, rhyloc::video::FRAME_S).unwrap();
        let size = out.size();
        let (rendered, _) = rendered(20, size, Terrain::Flat);
        let sent: Vec<&Vec<u8>> = (0..total).map(|k| &rendered[k % rendered.len()]).collect();
        for f in &sent {
            out.push(f).unwrap();
        }
        assert!(!path.exists(), "the file appears only when finished");
        assert_eq!(out.finish().unwrap(), total);
        assert!(!dir.join(format!("{name}.tmp")).exists());
        let decoded = if name.ends_with("mp4") {
            decode_mp4(&path, size)
        } else {
            decode_gif(&path, size)
        };
        assert_eq!(decoded.len(), total, "{name}");
        // H.264 pixel by pixel; the GIF over 4 × 4 blocks, the tile its ordered dither
        // keeps the mean of (pixel by pixel its 6–7 levels a channel are ~22 dB).
        let block = if name.ends_with("mp4") { 1 } else { 4 };
        for (k, got) in decoded.iter().enumerate() {
            let db = psnr_db(got, sent[k], size, block);
            assert!(db > 30.0, "{name} frame {k}: PSNR {db:.1} dB");
            // While the robot falls each frame differs: a decoded frame is nearer its
            // own source than the next one's (no frame lost or shifted).
            if k < 6 {
                let next = psnr_db(got, sent[k + 1], size, block);
                assert!(
                    db > next + 1.0,
                    "{name} frame {k}: {db:.1} dB, next {next:.1} dB"
                );
            }
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Peak signal-to-noise ratio (dB) of RGB image `a` against `b` of `size`, over the
/// means of `block` × `block` tiles.
fn psnr_db(a: &[u8], b: &[u8], size: (usize, usize), block: usize) -> f64 {
    let (w, h) = size;
    let (mut se, mut n) = (0.0, 0usize);
    for by in 0..h / block {
        for bx in 0..w / block {
            for c in 0..3 {
                let mean = |img: &[u8]| {
                    let mut s = 0.0;
                    for y in by * block..(by + 1) * block {
                        for x in bx * block..(bx + 1) * block {
                            s += img[3 * (y * w + x) + c] as f64;
                        }
                    }
                    s / (block * block) as f64
                };
                se += (mean(a) - mean(b)).powi(2);
                n += 1;
            }
        }
    }
    10.0 * (255.0f64 * 255.0 / (se / n as f64)).log10()
}

/// Every frame of an MP4's H.264 track, read by the `mp4` crate and decoded by
/// OpenH264, as RGB.
fn decode_mp4(path: &std::path::Path, size: (usize, usize)) -> Vec<Vec<u8>> {
    let bytes = std::fs::read(path).unwrap();
    let mut mp4 =
        mp4::Mp4Reader::read_header(std::io::Cursor::new(&bytes), bytes.len() as u64).unwrap();
    let (id, count, sps, pps) = {
        let t = mp4.tracks().values().next().expect("one track");
        assert_eq!(t.media_type().unwrap(), mp4::MediaType::H264);
        assert_eq!((t.width() as usize, t.height() as usize), size);
        assert_eq!(t.timescale(), 90_000);
        let sps = t.sequence_parameter_set().unwrap().to_vec();
        let pps = t.picture_parameter_set().unwrap().to_vec();
        (t.track_id(), t.sample_count(), sps, pps)
    };
    let mut dec = openh264::decoder::Decoder::new().unwrap();
    let mut out = Vec::new();
    let mut keep = |yuv: &openh264::decoder::DecodedYUV| {
        use openh264::formats::YUVSource;
        assert_eq!(yuv.dimensions(), size);
        let mut rgb = vec![0; 3 * size.0 * size.1];
        yuv.write_rgb8(&mut rgb);
        out.push(rgb);
    };
    // The frame period at the track's 90 kHz clock.
    let ticks = (rhyloc::video::FRAME_S * 90_000.0).round() as u64;
    let mut sync = Vec::new();
    for i in 1..=count {
        let s = mp4.read_sample(id, i).unwrap().expect("a sample");
        if s.is_sync {
            sync.push(i);
        }
        // Back to back, one frame period each.
        assert_eq!(
            (s.start_time, s.duration as u64),
            ((i as u64 - 1) * ticks, ticks)
        );
        // Length-prefixed NAL units (AVCC) to Annex-B, the parameter sets first.
        let mut annex_b = Vec::new();
        for ps in [&sps, &pps] {
            annex_b.extend_from_slice(&[0, 0, 0, 1]);
            annex_b.extend_from_slice(ps);
        }
        let mut rest = &s.bytes[..];
        while !rest.is_empty() {
            let n = u32::from_be_bytes(rest[..4].try_into().unwrap()) as usize;
            annex_b.extend_from_slice(&[0, 0, 0, 1]);
            annex_b.extend_from_slice(&rest[4..4 + n]);
            rest = &rest[4 + n..];
        }
        if let Some(yuv) = dec.decode(&annex_b).unwrap() {
            keep(&yuv);
        }
    }
    for yuv in dec.flush_remaining().unwrap() {
        keep(&yuv);
    }
    // A key frame (IDR) every 60 frames, and only there.
    let want: Vec<u32> = (1..=count).step_by(60).collect();
    assert_eq!(sync, want);
    out
}

/// Every frame of a GIF, read by the `gif` crate and composited as a viewer shows it
/// (each frame's opaque pixels over the picture so far), as RGB.
fn decode_gif(path: &std::path::Path, size: (usize, usize)) -> Vec<Vec<u8>> {
    let (w, h) = size;
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut d = opts.read_info(std::fs::File::open(path).unwrap()).unwrap();
    assert_eq!((d.width() as usize, d.height() as usize), size);
    let mut picture = vec![0u8; 3 * w * h];
    let mut out: Vec<Vec<u8>> = Vec::new();
    while let Some(f) = d.read_next_frame().unwrap() {
        assert_eq!(f.delay, 3, "hundredths of a second");
        assert_eq!(f.dispose, gif::DisposalMethod::Keep);
        // After the first, frames hold the rectangle that changed, over the last frame.
        if !out.is_empty() {
            assert_eq!(f.transparent, Some(255));
            let opaque = f.buffer.chunks_exact(4).filter(|p| p[3] > 0).count();
            assert!(opaque < w * h / 2, "{opaque} pixels stored");
        }
        let (fw, left, top) = (f.width as usize, f.left as usize, f.top as usize);
        for (k, px) in f.buffer.chunks_exact(4).enumerate() {
            if px[3] > 0 {
                let i = 3 * ((top + k / fw) * w + left + k % fw);
                picture[i..i + 3].copy_from_slice(&px[..3]);
            }
        }
        out.push(picture.clone());
    }
    out
}
