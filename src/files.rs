//! Reading and writing files: every failure names the file and what it was for; every
//! output is written atomically (a temporary file in the same folder, then a rename), so a
//! crash never leaves half a file and a good file is never replaced by a bad one.

use std::path::Path;

use crate::error::Error;

/// Reads a whole file; a failure names the file and `what` it was for.
pub fn read_bytes(path: &Path, what: &str) -> Result<Vec<u8>, Error> {
    std::fs::read(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: what.into(),
        source: e,
    })
}

/// Creates an output folder (and its parents); a failure names it.
pub fn create_out_dir(path: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: "cannot create the output folder".into(),
        source: e,
    })
}

/// [`read_bytes`] for text.
pub fn read_text(path: &Path, what: &str) -> Result<String, Error> {
    std::fs::read_to_string(path).map_err(|e| Error::Io {
        path: path.display().to_string(),
        what: what.into(),
        source: e,
    })
}

/// Writes `bytes` to `path` through a temporary file in the same directory.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Error> {
    use std::io::Write;
    let file = path.display().to_string();
    let io = |what: &str, e: std::io::Error| Error::Io {
        path: file.clone(),
        what: what.into(),
        source: e,
    };
    let tmp = path.with_extension("tmp");
    let mut f = std::fs::File::create(&tmp).map_err(|e| io("cannot create", e))?;
    f.write_all(bytes).map_err(|e| io("cannot write", e))?;
    f.sync_all().map_err(|e| io("cannot flush", e))?;
    std::fs::rename(&tmp, path).map_err(|e| io("cannot rename into place", e))
}

/// Removes a file if it is there; a failure other than its absence names it.
pub fn remove_if_exists(path: &Path) -> Result<(), Error> {
    match std::fs::remove_file(path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::Io {
            path: path.display().to_string(),
            what: "cannot remove".into(),
            source: e,
        }),
        _ => Ok(()),
    }
}

/// Appends `row` to the CSV file `path`, writing the header (the row type's field names)
/// first if the file is new. Rows are serde structs, so a file's writer and reader share
/// one type.
pub fn append_csv<R: serde::Serialize>(path: &Path, row: &R) -> Result<(), Error> {
    let io = |what: &str, e: std::io::Error| Error::Io {
        path: path.display().to_string(),
        what: what.into(),
        source: e,
    };
    let new = !path.exists();
    let f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(|e| io("cannot open", e))?;
    let mut w = csv::WriterBuilder::new().has_headers(new).from_writer(f);
    w.serialize(row).map_err(|e| Error::Config {
        file: path.display().to_string(),
        msg: format!("cannot write a CSV row: {e}"),
    })?;
    w.flush().map_err(|e| io("cannot write", e))
}

/// Reads every row of the CSV file `path` (with a header) as `R`; a bad row is named by
/// its line.
pub fn read_csv<R: serde::de::DeserializeOwned>(path: &Path, what: &str) -> Result<Vec<R>, Error> {
    let text = read_text(path, what)?;
    csv::Reader::from_reader(text.as_bytes())
        .deserialize()
        .enumerate()
        .map(|(i, r)| {
            r.map_err(|e| Error::Config {
                file: path.display().to_string(),
                msg: format!("line {}: {e}", i + 2),
            })
        })
        .collect()
}

/// `x` rounded to `decimals` places, for CSV columns that need no more.
pub fn round_to(x: f64, decimals: i32) -> f64 {
    let s = 10f64.powi(decimals);
    (x * s).round() / s
}

/// Keeps the header and the rows whose first column (an iteration) is at most `iteration`
/// of a per-iteration CSV file (a resumed run rewrites what came after its checkpoint); a
/// missing file is left missing.
pub fn truncate_csv(path: &Path, iteration: usize) -> Result<(), Error> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let kept: Vec<&str> = text
        .lines()
        .enumerate()
        .filter(|(i, l)| {
            *i == 0
                || l.split(',')
                    .next()
                    .and_then(|v| v.parse::<usize>().ok())
                    .is_some_and(|it| it <= iteration)
        })
        .map(|(_, l)| l)
        .collect();
    write_atomic(path, (kept.join("\n") + "\n").as_bytes())
}
