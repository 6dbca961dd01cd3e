//! A recorder plugin: `<scene>.signals.csv`, one row per recorded frame and one column per
//! signal of the run's layout, headed `group/name [unit]` (`displacement/x1 [rad]`,
//! `clutch/i1 [A]`, ...). The `--csv` output keeps the 8 columns of every engine; this one has
//! all the rig's signals, for tools that read CSV (MATLAB's `readtable`, pandas).
//!
//! Written as a user would write one, against the public API only:
//! [`fours_record::RecorderPlugin`] opens a [`fours_record::Recorder`] per run, and
//! `fours::Plugins::with_recorder` adds it to the CLI (examples/fours-signals-csv.rs). Rows
//! are flushed every [`FLUSH_EVERY`] frames, so a killed run leaves a readable file.

use fours_record::{Event, Frame, RecordError, Recorder, RecorderPlugin, Target, FLUSH_EVERY};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

/// The plugin: `<scene>.signals.csv` in the recordings folder.
pub struct SignalsCsv;

impl RecorderPlugin for SignalsCsv {
    fn name(&self) -> &'static str {
        "signals-csv"
    }
    fn create(&self, t: &Target) -> Result<Box<dyn Recorder>, RecordError> {
        let path = t.file("signals.csv");
        let open = |e: std::io::Error| RecordError::open(&path, e);
        let mut out = BufWriter::new(File::create(&path).map_err(open)?);
        let header: Vec<String> = ["n".to_string(), "t [s]".to_string()]
            .into_iter()
            .chain(
                t.layout
                    .signals
                    .iter()
                    .map(|s| format!("{}/{} [{}]", s.group, s.name, s.unit)),
            )
            .collect();
        writeln!(out, "{}", header.join(",")).map_err(open)?;
        Ok(Box::new(SignalsRecorder { path, out, rows: 0 }))
    }
}

struct SignalsRecorder {
    path: PathBuf,
    out: BufWriter<File>,
    rows: usize,
}

impl SignalsRecorder {
    fn fail(&self, e: std::io::Error) -> RecordError {
        RecordError::write(&self.path, e)
    }
}

impl Recorder for SignalsRecorder {
    fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
        let mut line = format!("{},{}", f.n, f.t);
        for v in f.values {
            line.push(',');
            line.push_str(&v.to_string());
        }
        writeln!(self.out, "{line}").map_err(|e| self.fail(e))?;
        self.rows += 1;
        if self.rows.is_multiple_of(FLUSH_EVERY) {
            self.out.flush().map_err(|e| self.fail(e))?;
        }
        Ok(())
    }

    /// Events are in the `.rrd` and `.mcap`; a table of signals has no column for them.
    fn event(&mut self, _: &Event) -> Result<(), RecordError> {
        Ok(())
    }

    fn finish(mut self: Box<Self>) -> Result<PathBuf, RecordError> {
        self.out.flush().map_err(|e| self.fail(e))?;
        Ok(self.path)
    }
}

#[cfg(test)]
mod tests;
