//! A run's outputs: the CSV and the recordings, opened before the first sample so an
//! unwritable path fails first, and their first error kept.

use super::signals::CSV_COLUMNS;
use super::{RunError, RunOptions};
use crate::setup::Setup;
use fours_model::SwitchState;
use fours_record::{Cause, Event, Frame, Layout, Level, Pose, Recorders, RunInfo, Target};
use std::path::PathBuf;

/// Switch events logged one by one; past this a run logs that it stopped logging them.
const MAX_SWITCH_EVENTS: u64 = 10_000;

/// Everything a run writes: the CSV, the recordings, and their first error.
pub(crate) struct Outputs {
    csv: Option<(PathBuf, csv::Writer<std::fs::File>)>,
    recorders: Option<Recorders>,
    pub(crate) rows: u64,
    switch_events: u64,
    pub(crate) error: Option<RunError>,
}

impl Outputs {
    /// Opens every output before the run starts, so an unwritable path fails first.
    pub(crate) fn open(
        setup: &Setup,
        opts: &RunOptions,
        layout: &Layout,
    ) -> Result<Self, RunError> {
        let loaded = &setup.input;
        let csv = match &opts.csv {
            None => None,
            Some(path) => {
                let out = |e: Cause| RunError::output(path, e);
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| out(e.into()))?;
                }
                let file = std::fs::File::create(path).map_err(|e| out(e.into()))?;
                let mut w = csv::Writer::from_writer(file);
                w.write_record(CSV_COLUMNS).map_err(|e| out(e.into()))?;
                Some((path.clone(), w))
            }
        };
        let recorders = match &opts.record_dir {
            None => None,
            Some(dir) => {
                let info = RunInfo {
                    scene_name: loaded.name(),
                    description: loaded.scene.description.clone(),
                    scene_toml: loaded.text.clone(),
                    program: format!("fours {}", env!("CARGO_PKG_VERSION")),
                    git_revision: crate::GIT_REVISION.to_string(),
                };
                let target = Target {
                    dir,
                    info: &info,
                    layout,
                    viewer: opts.viewer.as_deref(),
                };
                Some(Recorders::create(&opts.recorders, &target)?)
            }
        };
        let mut out = Outputs {
            csv,
            recorders,
            rows: 0,
            switch_events: 0,
            error: None,
        };
        for w in &loaded.warnings {
            out.event(0, 0.0, Level::Warning, w.clone());
        }
        Ok(out)
    }

    /// Whether anything is written at all (else rows need not be computed).
    pub(crate) fn writes(&self) -> bool {
        self.csv.is_some() || self.recorders.is_some()
    }

    /// Whether the recorders want the layout's values.
    pub(crate) fn records(&self) -> bool {
        self.recorders.is_some()
    }

    /// One kept row: the CSV's columns `t,x1,v1,x2,u1,u2` and switch bits, and the layout's
    /// values and body poses for the recorders.
    pub(crate) fn row(
        &mut self,
        n: u64,
        csv: [f64; 6],
        bits: [u8; 2],
        values: &[f64],
        bodies: &[Pose],
    ) {
        if self.error.is_some() {
            return;
        }
        self.rows += 1;
        if let Some((path, w)) = &mut self.csv {
            let rec = csv.map(|v| v.to_string());
            let [s1, s2] = bits.map(|b| b.to_string());
            if let Err(e) = w.write_record(
                rec.iter()
                    .map(String::as_str)
                    .chain([s1.as_str(), s2.as_str()]),
            ) {
                self.error = Some(RunError::output(path, e));
            }
        }
        if let Some(rec) = &mut self.recorders {
            if let Err(e) = rec.frame(&Frame {
                n,
                t: csv[0],
                values,
                bodies,
            }) {
                self.error = Some(e.into());
            }
        }
    }

    pub(crate) fn event(&mut self, n: u64, t: f64, level: Level, text: String) {
        if let (Some(rec), None) = (&mut self.recorders, &self.error) {
            if let Err(e) = rec.event(&Event { n, t, level, text }) {
                self.error = Some(e.into());
            }
        }
    }

    /// A measured signal beside the run's, for the recorders.
    pub(crate) fn series(&mut self, s: &fours_record::Series) {
        if let (Some(rec), None) = (&mut self.recorders, &self.error) {
            if let Err(e) = rec.series(s) {
                self.error = Some(e.into());
            }
        }
    }

    pub(crate) fn switch(&mut self, n: u64, t: f64, state: SwitchState) {
        let [s1, s2] = state.bits();
        self.switch_to(n, t, || format!("switch to S = [{s1}, {s2}]"));
    }

    /// Logs a switch event described by `text`, up to [`MAX_SWITCH_EVENTS`] of them.
    pub(crate) fn switch_to(&mut self, n: u64, t: f64, text: impl FnOnce() -> String) {
        self.switch_events += 1;
        if self.switch_events <= MAX_SWITCH_EVENTS {
            self.event(n, t, Level::Info, text());
        } else if self.switch_events == MAX_SWITCH_EVENTS + 1 {
            self.event(
                n,
                t,
                Level::Warning,
                format!(
                    "more than {MAX_SWITCH_EVENTS} switches: the rest are not logged one by one"
                ),
            );
        }
    }

    pub(crate) fn finish(self) -> Result<Vec<PathBuf>, RunError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if let Some((path, mut w)) = self.csv {
            w.flush().map_err(|e| RunError::output(&path, e))?;
        }
        match self.recorders {
            Some(r) => Ok(r.finish()?),
            None => Ok(vec![]),
        }
    }
}
