//! Writing a record: one CSV file with a header row (column names) plus a JSON metadata file
//! holding every setting and each column's unit and description. Both are written atomically
//! (temporary file in the same directory, then rename), so an interrupted run leaves no file
//! that looks complete. The two are one unit: the metadata records the CSV's length and CRC-32
//! (`csv_bytes`, `csv_crc32`), which [`check_pair`] (and Python's `flexkin.load_run`) verify, so a
//! CSV beside the metadata of another run (a run killed between the two renames into a directory
//! holding an earlier one) is refused. Temporary names are unique per process, call and time, so
//! concurrent runs into one directory do not share them.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use crate::error::SimError;
use crate::record::Record;

/// `<path>.<pid>.<counter>.<nanos>.tmp`: unique per process, call and time.
fn temp_name(path: &Path) -> PathBuf {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos())
        .unwrap_or(0);
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(
        ".{}.{}.{nanos}.tmp",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    PathBuf::from(tmp)
}

/// Writes `bytes` to `path` via a uniquely named temporary file in the same directory
/// (`<name>.<pid>.<counter>.<nanos>.tmp`) + rename. Errors name the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    let tmp = temp_name(path);
    let write = || -> std::io::Result<()> {
        let mut f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    };
    write().map_err(|e| {
        let _ = fs::remove_file(&tmp);
        SimError::io(path, e)
    })
}

/// CRC-32 (IEEE 802.3, the one of zlib and Python's `zlib.crc32`) of `bytes`.
pub fn crc32(bytes: &[u8]) -> u32 {
    let mut c = Crc32::default();
    c.update(bytes);
    c.finish()
}

/// CRC-32 computed piece by piece: [`crc32`] of the concatenation of every [`Crc32::update`].
#[derive(Clone, Copy, Debug)]
pub struct Crc32(u32);

impl Default for Crc32 {
    fn default() -> Self {
        Crc32(!0u32)
    }
}

impl Crc32 {
    const TABLE: [u32; 256] = {
        let mut t = [0u32; 256];
        let mut i = 0;
        while i < 256 {
            let mut c = i as u32;
            let mut k = 0;
            while k < 8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
                k += 1;
            }
            t[i] = c;
            i += 1;
        }
        t
    };

    /// Adds `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        let mut c = self.0;
        for &b in bytes {
            c = Self::TABLE[((c ^ b as u32) & 0xFF) as usize] ^ (c >> 8);
        }
        self.0 = c;
    }

    /// The CRC of everything added.
    pub fn finish(&self) -> u32 {
        !self.0
    }
}

/// A file written as a stream and published atomically: the bytes go to a uniquely named
/// temporary file beside `path` (as [`write_atomic`]'s), counted and CRC-32'd on the way;
/// [`AtomicFile::commit`] syncs it and renames it to `path`. Dropped without a commit (an
/// error, a panic), the temporary file is removed, so `path` never holds a partial file.
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<std::io::BufWriter<fs::File>>,
    bytes: u64,
    crc: Crc32,
}

impl AtomicFile {
    /// Creates the temporary file for `path`. Errors name `path`.
    pub fn create(path: &Path) -> Result<Self, SimError> {
        let tmp = temp_name(path);
        let f = fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| SimError::io(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            tmp,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, f)),
            bytes: 0,
            crc: Crc32::default(),
        })
    }

    /// Bytes written so far.
    pub fn bytes(&self) -> u64 {
        self.bytes
    }

    /// CRC-32 of the bytes written so far.
    pub fn crc32(&self) -> u32 {
        self.crc.finish()
    }

    /// Flushes, syncs and renames the file to its path; returns `(bytes, crc32)`.
    pub fn commit(mut self) -> Result<(u64, u32), SimError> {
        let out = self.out.take();
        let done = (|| -> std::io::Result<()> {
            if let Some(w) = out {
                let f = w.into_inner().map_err(|e| e.into_error())?;
                f.sync_all()?;
            }
            fs::rename(&self.tmp, &self.path)
        })();
        done.map_err(|e| SimError::io(&self.path, e))?;
        Ok((self.bytes, self.crc.finish()))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let w = self
            .out
            .as_mut()
            .ok_or_else(|| std::io::Error::other("file already committed"))?;
        let n = w.write(buf)?;
        self.bytes += n as u64;
        self.crc.update(&buf[..n]);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.as_mut().map_or(Ok(()), |w| w.flush())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Checks that `stem` is a plain file name (non-empty, no path separator, not `.` or `..`, no
/// NUL), so that `dir/<stem>.csv` stays inside `dir`.
pub fn check_stem(stem: &str) -> Result<(), SimError> {
    let bad = stem.is_empty()
        || stem == "."
        || stem == ".."
        || stem.contains(['/', '\\', '\0'])
        || Path::new(stem).components().count() != 1;
    if bad {
        Err(SimError::invalid(
            "stem",
            format!("must be a plain file name without path separators, got {stem:?}"),
        ))
    } else {
        Ok(())
    }
}

/// Refuses a run whose outputs `dir/<stem>.csv` and `dir/<stem>.json` include one of its input
/// files `inputs` (each with the argument that named it): writing the output would destroy the
/// input. The same file is the same canonical path (symbolic links resolved) or, on Unix, the
/// same device and inode (a hard link). Outputs that do not exist yet cannot be an input.
pub fn check_outputs_spare_inputs(
    dir: &Path,
    stem: &str,
    inputs: &[(&'static str, &Path)],
) -> Result<(), SimError> {
    for ext in ["csv", "json"] {
        let out = dir.join(format!("{stem}.{ext}"));
        let Ok(out_meta) = fs::metadata(&out) else {
            continue;
        };
        for (argument, input) in inputs {
            let same_path = match (fs::canonicalize(&out), fs::canonicalize(input)) {
                (Ok(a), Ok(b)) => a == b,
                _ => false,
            };
            #[cfg(unix)]
            let same_inode = {
                use std::os::unix::fs::MetadataExt as _;
                fs::metadata(input)
                    .is_ok_and(|m| m.dev() == out_meta.dev() && m.ino() == out_meta.ino())
            };
            #[cfg(not(unix))]
            let same_inode = {
                let _ = &out_meta;
                false
            };
            if same_path || same_inode {
                return Err(SimError::invalid(
                    *argument,
                    format!(
                        "{} is also an output of this run ({}): it would be overwritten; choose \
                         another output directory or stem",
                        input.display(),
                        out.display()
                    ),
                ));
            }
        }
    }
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
    metadata_text(record, record.metadata.clone())
}

/// [`metadata_json`] with `meta` in place of the record's metadata.
fn metadata_text(record: &Record, mut meta: serde_json::Value) -> String {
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
/// atomically; the metadata holds `csv_bytes` and `csv_crc32` of the CSV (module docs). Returns
/// the two paths. Errors: [`SimError::InvalidConfig`] for a `stem` that is no plain file name
/// ([`check_stem`]), [`SimError::Io`] naming the path.
pub fn write_record(
    record: &Record,
    dir: &Path,
    stem: &str,
) -> Result<(PathBuf, PathBuf), SimError> {
    check_stem(stem)?;
    fs::create_dir_all(dir).map_err(|e| SimError::io(dir, e))?;
    let csv = dir.join(format!("{stem}.csv"));
    let json = dir.join(format!("{stem}.json"));
    let text = to_csv(record);
    let mut meta = record.metadata.clone();
    if let Some(obj) = meta.as_object_mut() {
        obj.insert("csv_bytes".into(), text.len().into());
        obj.insert("csv_crc32".into(), crc32(text.as_bytes()).into());
    }
    write_atomic(&csv, text.as_bytes())?;
    write_atomic(&json, metadata_text(record, meta).as_bytes())?;
    Ok((csv, json))
}

/// Checks that the metadata file `json` belongs to the CSV `csv` (its `csv_bytes` and
/// `csv_crc32` match the CSV's bytes; metadata without them, from versions before the check, is
/// accepted). Errors: [`SimError::Parse`] naming both files on a mismatch, [`SimError::Io`].
pub fn check_pair(csv: &Path, json: &Path) -> Result<(), SimError> {
    let bytes = fs::read(csv).map_err(|e| SimError::io(csv, e))?;
    let text = fs::read_to_string(json).map_err(|e| SimError::io(json, e))?;
    let meta: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SimError::Parse(format!("{}: {e}", json.display())))?;
    let len = meta.get("csv_bytes").and_then(|v| v.as_u64());
    let crc = meta.get("csv_crc32").and_then(|v| v.as_u64());
    match (len, crc) {
        (None, None) => Ok(()),
        (Some(l), Some(c)) if l == bytes.len() as u64 && c == u64::from(crc32(&bytes)) => Ok(()),
        _ => Err(SimError::Parse(format!(
            "{} does not belong to {}: its csv_bytes/csv_crc32 do not match the CSV (files of \
             two different runs?)",
            json.display(),
            csv.display()
        ))),
    }
}

/// Reads a CSV written by [`write_record`] back into `(names, columns)`.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), SimError> {
    let text = fs::read_to_string(path).map_err(|e| SimError::io(path, e))?;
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
