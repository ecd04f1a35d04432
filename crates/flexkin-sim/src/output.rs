//! Writing a record: one CSV file with a header row (column names) plus a JSON metadata file
//! holding every setting and each column's unit and description. Both are written atomically
//! (temporary file in the same directory, then rename), so an interrupted run leaves no file
//! that looks complete.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::SimError;
use crate::record::Record;

/// Writes `bytes` to `path` via `path.tmp` + rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    fs::rename(&tmp, path)?;
    Ok(())
}

/// The CSV text of a record: header of column names, then one row per sample; values printed
/// with Rust's shortest round-trip formatting (so parsing gives back the exact f64).
pub fn to_csv(record: &Record) -> String {
    let mut s = String::new();
    s.push_str(&record.names().join(","));
    s.push('\n');
    for r in 0..record.len() {
        for (i, c) in record.columns.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            s.push_str(&format!("{:?}", c.data[r]));
        }
        s.push('\n');
    }
    s
}

/// The metadata JSON: the record's metadata object plus a `columns` array of
/// `{name, unit, description}`.
pub fn metadata_json(record: &Record) -> String {
    let mut meta = record.metadata.clone();
    let cols: Vec<serde_json::Value> = record
        .columns
        .iter()
        .map(|c| serde_json::json!({"name": c.name, "unit": c.unit, "description": c.description}))
        .collect();
    if let Some(obj) = meta.as_object_mut() {
        obj.insert("columns".into(), serde_json::Value::Array(cols));
    }
    serde_json::to_string_pretty(&meta).unwrap_or_else(|_| "{}".into()) + "\n"
}

/// Writes `dir/<stem>.csv` and `dir/<stem>.json` (creating `dir`), data first, metadata last, each
/// atomically. Returns the two paths.
pub fn write_record(
    record: &Record,
    dir: &Path,
    stem: &str,
) -> Result<(PathBuf, PathBuf), SimError> {
    fs::create_dir_all(dir)?;
    let csv = dir.join(format!("{stem}.csv"));
    let json = dir.join(format!("{stem}.json"));
    write_atomic(&csv, to_csv(record).as_bytes())?;
    write_atomic(&json, metadata_json(record).as_bytes())?;
    Ok((csv, json))
}

/// Reads a CSV written by [`write_record`] back into `(names, columns)`.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), SimError> {
    let text = fs::read_to_string(path)?;
    let mut lines = text.lines();
    let names: Vec<String> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); names.len()];
    for (ln, line) in lines.enumerate() {
        for (i, v) in line.split(',').enumerate() {
            let x: f64 = v.parse().map_err(|_| {
                SimError::Parse(format!(
                    "{}: line {}: bad number `{v}`",
                    path.display(),
                    ln + 2
                ))
            })?;
            if let Some(c) = cols.get_mut(i) {
                c.push(x);
            }
        }
    }
    Ok((names, cols))
}
