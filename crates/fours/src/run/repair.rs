//! `fours repair`: the way back after a SIGKILL, when nothing could be closed. A killed
//! `.rrd` or `.mcap` is rewritten into a finished file holding every whole record; a CSV
//! (a run's, or a study's table left as `<name>.partial`) loses its partial last row and gets
//! its own name. Each is written beside the original and renamed over it, under the outputs'
//! lock, so a file that a live run is still writing is refused.

use super::outputs::OutputLock;
use fours_record::read::ReadError;
use fours_record::Cause;
use std::path::{Path, PathBuf};

/// What a repair wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Repair {
    /// The repaired file (a `.partial` file's complete name).
    pub file: PathBuf,
    /// Records kept: messages of a recording, rows of a CSV.
    pub kept: u64,
    /// "messages" or "rows".
    pub what: &'static str,
    /// What was cut off, when the file did not end with a whole record.
    pub cut: Option<String>,
}

fn error(path: &Path, e: impl Into<Cause>) -> ReadError {
    ReadError {
        path: path.to_path_buf(),
        source: e.into(),
    }
}

/// Repairs `path` (`.rrd`, `.mcap`, `.csv`, or any of these with `.partial`).
pub fn repair(path: &Path) -> Result<Repair, ReadError> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
    let name = name.ok_or_else(|| error(path, "not a file"))?;
    let target = match name.strip_suffix(".partial") {
        Some(whole) => path.with_file_name(whole),
        None => path.to_path_buf(),
    };
    let kind = target.extension().and_then(|e| e.to_str()).unwrap_or("");
    if !["rrd", "mcap", "csv"].contains(&kind) {
        return Err(error(
            path,
            "not a recording or CSV of fours: repair takes .rrd, .mcap and .csv files (or their .partial)",
        ));
    }
    if !path.is_file() {
        return Err(error(path, "no such file"));
    }
    let dir = target.parent().unwrap_or(Path::new(""));
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let stem = target
        .file_stem()
        .map_or(String::new(), |s| s.to_string_lossy().into_owned());
    let _lock = OutputLock::acquire(dir, &stem).map_err(|e| error(path, e))?;
    let mut temp = target.as_os_str().to_owned();
    temp.push(".repairing");
    let temp = PathBuf::from(temp);
    let written = match kind {
        "rrd" => fours_record::repair::rrd(path, &temp).map(|r| (r.records, "messages", r.cut)),
        "mcap" => fours_record::repair::mcap(path, &temp).map(|r| (r.records, "messages", r.cut)),
        _ => csv(path, &temp).map(|(rows, cut)| (rows, "rows", cut)),
    };
    let (kept, what, cut) = written.inspect_err(|_| {
        let _ = std::fs::remove_file(&temp);
    })?;
    std::fs::rename(&temp, &target).map_err(|e| error(&target, e))?;
    if target != path {
        std::fs::remove_file(path).map_err(|e| error(path, e))?;
    }
    Ok(Repair {
        file: target,
        kept,
        what,
        cut,
    })
}

/// Copies the CSV's whole lines (up to its last newline) into `to`: the rows after the
/// header, and what was cut.
fn csv(from: &Path, to: &Path) -> Result<(u64, Option<String>), ReadError> {
    let bytes = std::fs::read(from).map_err(|e| error(from, e))?;
    let whole = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    if whole == 0 {
        return Err(error(from, "not even a whole header line"));
    }
    std::fs::write(to, &bytes[..whole]).map_err(|e| error(to, e))?;
    let lines = bytes[..whole].iter().filter(|&&b| b == b'\n').count() as u64;
    let tail = bytes.len() - whole;
    let cut = (tail > 0).then(|| format!("a partial last row of {tail} bytes"));
    Ok((lines - 1, cut))
}
