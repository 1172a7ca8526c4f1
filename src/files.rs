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

/// Rewrites a CSV file whose header is not `header` (a run resumed by another rhyloc version,
/// with other columns) under `header`: each row's value of a column both headers name is
/// kept, a column new in `header` reads `NaN`. Returns the old columns `header` lacks, whose
/// values are dropped, if it rewrote the file: not when the header is already `header` or
/// the file is missing.
pub fn upgrade_csv_header(path: &Path, header: &str) -> Result<Option<Vec<String>>, Error> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(None);
    };
    let mut lines = text.lines();
    let old: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let new: Vec<&str> = header.split(',').collect();
    if old == new {
        return Ok(None);
    }
    let source: Vec<Option<usize>> = new
        .iter()
        .map(|n| old.iter().position(|o| o == n))
        .collect();
    let mut out = String::with_capacity(text.len());
    out.push_str(header);
    out.push('\n');
    for line in lines.filter(|l| !l.is_empty()) {
        let values: Vec<&str> = line.split(',').collect();
        let row: Vec<&str> = source
            .iter()
            .map(|i| i.and_then(|i| values.get(i).copied()).unwrap_or("NaN"))
            .collect();
        out.push_str(&row.join(","));
        out.push('\n');
    }
    write_atomic(path, out.as_bytes())?;
    Ok(Some(
        old.iter()
            .filter(|o| !new.contains(o))
            .map(|o| o.to_string())
            .collect(),
    ))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_older_header_is_rewritten_by_column_name() {
        let dir = std::env::temp_dir().join(format!("rhyloc-upgrade-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("metrics.csv");
        // An older version: no `c`, and an `old` column this version dropped.
        std::fs::write(&path, "iteration,a,old,b\n1,0.5,9,2.0\n2,0.25,8,4.0\n").unwrap();
        let dropped = upgrade_csv_header(&path, "iteration,a,b,c").unwrap();
        assert_eq!(dropped, Some(vec!["old".to_string()]));
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "iteration,a,b,c\n1,0.5,2.0,NaN\n2,0.25,4.0,NaN\n"
        );
        // Already current, or missing: left alone.
        assert_eq!(upgrade_csv_header(&path, "iteration,a,b,c").unwrap(), None);
        let missing = dir.join("none.csv");
        assert_eq!(upgrade_csv_header(&missing, "iteration").unwrap(), None);
        assert!(!missing.exists());
        std::fs::remove_dir_all(&dir).ok();
    }
}
