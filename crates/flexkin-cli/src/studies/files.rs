//! Writing a study's files: every file atomically (`flexkin_sim::output`), named in the error.

use std::path::Path;

use flexkin_sim::Record;

use flexkin_eval::evaluation::StudyError;

/// Writes `text` to `path` atomically.
pub fn write_atomic(path: &Path, text: &str) -> Result<(), StudyError> {
    flexkin_sim::output::write_atomic(path, text.as_bytes())
        .map_err(|e| StudyError(format!("writing {}: {e}", path.display())))
}

/// Writes a record as `dir/stem.csv` + `dir/stem.json` (the simulator's layout).
pub fn save_run(dir: &Path, stem: &str, rec: &Record) -> Result<(), StudyError> {
    flexkin_sim::output::write_record(rec, dir, stem)
        .map(|_| ())
        .map_err(|e| StudyError(format!("writing {stem}: {e}")))
}
