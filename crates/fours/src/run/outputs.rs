//! A run's outputs: the CSV and the recordings, opened before the first sample so an
//! unwritable path fails first, and their first error kept.

use super::signals::CSV_COLUMNS;
use super::{RunError, RunOptions};
use crate::setup::Setup;
use fours_model::SwitchState;
use fours_record::{
    Background, Cause, Event, Frame, Layout, Level, Pose, Recorders, RunInfo, Target,
};
use std::path::{Path, PathBuf};

/// Switch events logged one by one; past this a run logs that it stopped logging them.
const MAX_SWITCH_EVENTS: u64 = 10_000;

/// An advisory lock on the outputs of one name in a folder (`<dir>/.<name>.lock`, for
/// `<dir>/<name>.*`), held while a run or a study writes them, so two writers never
/// interleave one file: the second gets an error naming the holder. Writers of other names
/// share the folder (a job array's shards, scenes run side by side). The OS releases the
/// lock with the process, even on SIGKILL.
pub struct OutputLock {
    file: std::fs::File,
    /// The length of the holder's text, before the reserve.
    holder: u64,
}

/// Where the holder's text ends in a lock file; the disk reserve comes after it.
const HOLDER_BYTES: u64 = 4096;

/// Disk space a run holds in its lock file while it writes, freed when a write fails so that
/// the recordings can still be closed on a full disk (the `.rrd`'s footer and the MCAP's last
/// chunk and summary fit in it).
pub(super) const RESERVE_BYTES: i64 = 8 << 20;

impl OutputLock {
    /// The lock file of `name`'s outputs in a folder.
    pub fn file_name(name: &str) -> String {
        format!(".{name}.lock")
    }

    /// Locks `dir`'s outputs named `name` (the folder created if missing), or says who holds
    /// them.
    pub fn acquire(dir: &Path, name: &str) -> Result<Self, String> {
        use std::io::{Read, Seek, Write};
        std::fs::create_dir_all(dir).map_err(|e| format!("cannot create it: {e}"))?;
        let path = dir.join(Self::file_name(name));
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| format!("cannot open the lock {}: {e}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let mut holder = vec![];
                let _ = (&mut file).take(HOLDER_BYTES).read_to_end(&mut holder);
                let holder = String::from_utf8_lossy(&holder);
                return Err(format!(
                    "another fours is writing {name}.* here ({}); wait for it to finish or choose another --out",
                    holder.trim_end_matches('\0').trim()
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(format!("cannot lock {}: {e}", path.display()))
            }
        }
        // Who holds it, for the next writer's message; the lock, not the text, excludes.
        let mut holder = format!(
            "pid {}: {}",
            std::process::id(),
            std::env::args().collect::<Vec<_>>().join(" ")
        );
        let mut end = holder.len().min(HOLDER_BYTES as usize - 1);
        while !holder.is_char_boundary(end) {
            end -= 1;
        }
        holder.truncate(end);
        let _ = file
            .set_len(0)
            .and_then(|_| file.rewind())
            .and_then(|_| file.write_all(holder.as_bytes()));
        Ok(OutputLock {
            file,
            holder: holder.len() as u64,
        })
    }

    /// Holds [`RESERVE_BYTES`] of disk in the lock file (best effort: on a disk without them
    /// the run goes on without a reserve).
    fn reserve(&self) {
        #[cfg(unix)]
        {
            use std::os::fd::AsRawFd;
            // SAFETY: a valid open descriptor; the call only allocates blocks of this file.
            unsafe {
                libc::posix_fallocate(
                    self.file.as_raw_fd(),
                    HOLDER_BYTES as libc::off_t,
                    RESERVE_BYTES as libc::off_t,
                );
            }
        }
    }

    /// Frees the reserve: the lock file keeps only its holder's text.
    fn release(&self) {
        if self.file.metadata().is_ok_and(|m| m.len() > self.holder) {
            let _ = self.file.set_len(self.holder);
        }
    }

    /// Locks every distinct (folder, name) of `outputs` (an empty folder is the current one).
    pub fn acquire_all<'a>(
        outputs: impl IntoIterator<Item = (&'a Path, &'a str)>,
    ) -> Result<Vec<Self>, (PathBuf, String)> {
        let mut seen: Vec<(PathBuf, &str)> = vec![];
        let mut locks = vec![];
        for (dir, name) in outputs {
            let dir = folder(dir);
            let _ = std::fs::create_dir_all(dir);
            let key = (
                dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf()),
                name,
            );
            if seen.contains(&key) {
                continue;
            }
            locks.push(Self::acquire(dir, name).map_err(|e| (dir.to_path_buf(), e))?);
            seen.push(key);
        }
        Ok(locks)
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        self.release();
    }
}

/// The name of a run's recordings: the scene's, or `<scene>-<variant>` for a study's run.
fn outputs_name(setup: &Setup, opts: &RunOptions) -> String {
    match &opts.variant {
        Some(v) => format!("{}-{v}", setup.input.name()),
        None => setup.input.name(),
    }
}

/// `<file>.partial`, where a table or a run's CSV is written until it is complete and then
/// renamed: a file under its own name is whole.
pub fn partial(path: &Path) -> PathBuf {
    let mut name = path.as_os_str().to_owned();
    name.push(".partial");
    PathBuf::from(name)
}

/// An output's folder: `dir`, or the current one for an empty path.
fn folder(dir: &Path) -> &Path {
    if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    }
}

/// Everything a run writes: the CSV, the recordings, and their first error.
pub(crate) struct Outputs {
    /// The recordings, written on a thread of their own so that the run's loop only hands
    /// rows over. Before the locks: a run unwinding from a panic drops the fields in this
    /// order, and its recorders write what they still hold while the folders are locked.
    recorders: Option<Background>,
    /// The recorders once their thread has ended, to be finished.
    stopped: Option<Recorders>,
    /// The CSV's name and its writer into `<name>.partial` (`None` once a write failed).
    csv: Option<(PathBuf, Option<csv::Writer<std::fs::File>>)>,
    locks: Vec<OutputLock>,
    pub(crate) rows: u64,
    switch_events: u64,
    pub(crate) error: Option<RunError>,
}

impl Outputs {
    /// Opens every output before the run starts, so an unwritable path fails first; if one
    /// cannot be opened, whatever this made (its files and locks, folders it created and
    /// left empty) is removed, and nothing of other names.
    pub(crate) fn open(
        setup: &Setup,
        opts: &RunOptions,
        layout: &Layout,
    ) -> Result<Self, RunError> {
        // (folder, name of the outputs, files of that name this run writes there).
        let mut outputs: Vec<(&Path, String)> = vec![];
        if let Some(csv) = &opts.csv {
            let stem = csv
                .file_stem()
                .map_or("run".into(), |s| s.to_string_lossy().into_owned());
            outputs.push((csv.parent().unwrap_or(Path::new("")), stem));
        }
        if let Some(dir) = &opts.record_dir {
            outputs.push((dir, outputs_name(setup, opts)));
        }
        let before: Vec<(PathBuf, &str, Option<Vec<std::ffi::OsString>>)> = outputs
            .iter()
            .map(|(d, name)| {
                let d = folder(d);
                let entries = std::fs::read_dir(d)
                    .ok()
                    .map(|r| r.filter_map(|e| e.ok().map(|e| e.file_name())).collect());
                (d.to_path_buf(), name.as_str(), entries)
            })
            .collect();
        let made_empty = |before: &[(PathBuf, &str, Option<Vec<std::ffi::OsString>>)]| {
            for (dir, _, entries) in before.iter().rev() {
                if entries.is_none() {
                    let _ = std::fs::remove_dir(dir);
                }
            }
        };
        let mut locks = match OutputLock::acquire_all(outputs.iter().map(|(d, n)| (*d, n.as_str())))
        {
            Ok(locks) => Some(locks),
            Err((dir, e)) => {
                made_empty(&before);
                return Err(RunError::output(&dir, e));
            }
        };
        Self::open_in(setup, opts, layout, &mut locks).inspect_err(|_| {
            // Still locked: the new files of these names are this run's.
            for (dir, name, entries) in &before {
                let lock = OutputLock::file_name(name);
                for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
                    let file = e.file_name();
                    let ours = file.to_str().is_some_and(|f| {
                        f == lock
                            || f.strip_prefix(*name)
                                .is_some_and(|rest| rest.starts_with('.'))
                    });
                    let new = entries.as_ref().is_none_or(|old| !old.contains(&file));
                    if ours && new {
                        let _ = std::fs::remove_file(e.path());
                    }
                }
            }
            made_empty(&before);
        })
    }

    /// [`Outputs::open`] in the locked folders; the locks are taken only on success.
    fn open_in(
        setup: &Setup,
        opts: &RunOptions,
        layout: &Layout,
        locks: &mut Option<Vec<OutputLock>>,
    ) -> Result<Self, RunError> {
        let loaded = &setup.input;
        let csv = match &opts.csv {
            None => None,
            Some(path) => {
                let out = |e: Cause| RunError::output(path, e);
                if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| out(e.into()))?;
                }
                let file = std::fs::File::create(partial(path)).map_err(|e| out(e.into()))?;
                let mut w = csv::Writer::from_writer(file);
                w.write_record(CSV_COLUMNS).map_err(|e| out(e.into()))?;
                Some((path.clone(), Some(w)))
            }
        };
        let recorders = match &opts.record_dir {
            None => None,
            Some(dir) => {
                let (application, recording_name) = match &opts.variant {
                    Some(v) => (loaded.name(), v.clone()),
                    None => ("fours".to_string(), loaded.name()),
                };
                let info = RunInfo {
                    scene_name: outputs_name(setup, opts),
                    application,
                    recording_name,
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
                Some(Recorders::create(&opts.recorders, &target)?.in_background())
            }
        };
        let mut out = Outputs {
            locks: locks.take().unwrap_or_default(),
            csv,
            recorders,
            stopped: None,
            rows: 0,
            switch_events: 0,
            error: None,
        };
        if out.recorders.is_some() {
            out.locks.iter().for_each(OutputLock::reserve);
        }
        for w in &loaded.warnings {
            out.event(0, 0.0, Level::Warning, w.clone());
        }
        Ok(out)
    }

    /// Whether anything is written at all (else rows need not be computed).
    pub(crate) fn writes(&self) -> bool {
        self.csv.is_some() || self.records()
    }

    /// Whether the recorders want the layout's values.
    pub(crate) fn records(&self) -> bool {
        self.recorders.is_some() || self.stopped.is_some()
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
        if let Some((path, Some(w))) = &mut self.csv {
            let rec = csv.map(|v| v.to_string());
            let [s1, s2] = bits.map(|b| b.to_string());
            if let Err(e) = w.write_record(
                rec.iter()
                    .map(String::as_str)
                    .chain([s1.as_str(), s2.as_str()]),
            ) {
                self.error = Some(RunError::output(&partial(path), e));
                self.csv = None;
            }
        }
        if let Some(rec) = &mut self.recorders {
            let frame = Frame {
                n,
                t: csv[0],
                values,
                bodies,
            };
            if rec.frame(&frame).is_err() {
                self.stop_recording();
            }
        }
    }

    /// Ends the recorders' thread once everything queued is written: after a write there
    /// failed (the run then stops writing, with that error), or to finish.
    #[cold]
    fn stop_recording(&mut self) {
        if let Some(rec) = self.recorders.take() {
            let (recorders, error) = rec.stop();
            self.stopped = Some(recorders);
            if let Some(e) = error {
                self.error.get_or_insert(e.into());
            }
        }
    }

    pub(crate) fn event(&mut self, n: u64, t: f64, level: Level, text: String) {
        if let (Some(rec), None) = (&mut self.recorders, &self.error) {
            if rec.event(Event { n, t, level, text }).is_err() {
                self.stop_recording();
            }
        }
    }

    /// A measured signal beside the run's, for the recorders.
    pub(crate) fn series(&mut self, s: &fours_record::Series) {
        if let (Some(rec), None) = (&mut self.recorders, &self.error) {
            if rec.series(s).is_err() {
                self.stop_recording();
            }
        }
    }

    pub(crate) fn switch(&mut self, n: u64, t: f64, state: SwitchState) {
        let [s1, s2] = state.bits();
        self.switch_to(n, t, || format!("switch to S = [{s1}, {s2}]"));
    }

    /// Logs a switch event described by `text`, up to [`MAX_SWITCH_EVENTS`] of them. Whether
    /// later switches are still logged: past the last one, a caller need not look for them.
    #[inline(always)]
    pub(crate) fn switch_to(&mut self, n: u64, t: f64, text: impl FnOnce() -> String) -> bool {
        self.switch_events += 1;
        if self.switch_events <= MAX_SWITCH_EVENTS {
            self.event(n, t, Level::Info, text());
        } else if self.switch_events == MAX_SWITCH_EVENTS + 1 {
            self.too_many_switches(n, t);
        }
        self.switch_events <= MAX_SWITCH_EVENTS
    }

    #[cold]
    fn too_many_switches(&mut self, n: u64, t: f64) {
        self.event(
            n,
            t,
            Level::Warning,
            format!("more than {MAX_SWITCH_EVENTS} switches: the rest are not logged one by one"),
        );
    }

    /// Closes every output, after a write error too: the CSV is renamed to its name when
    /// every row of it was written (a CSV that failed stays `.partial`), and each recording is
    /// closed. The first error is returned.
    pub(crate) fn finish(mut self) -> Result<Vec<PathBuf>, RunError> {
        // What is still queued is written first; its error is the run's too.
        self.stop_recording();
        if self.error.is_some() {
            // Perhaps a full disk: the reserve is what the recordings close into.
            self.locks.iter().for_each(OutputLock::release);
        }
        let mut first = self.error;
        if let Some((path, Some(mut w))) = self.csv {
            let part = partial(&path);
            let done = w
                .flush()
                .and_then(|()| std::fs::rename(&part, &path))
                .map_err(|e| RunError::output(&part, e));
            if let Err(e) = done {
                first.get_or_insert(e);
            }
        }
        let recordings = match self.stopped {
            Some(r) => r.finish().map_err(RunError::from),
            None => Ok(vec![]),
        };
        match (first, recordings) {
            (Some(e), _) | (None, Err(e)) => Err(e),
            (None, Ok(files)) => Ok(files),
        }
    }
}
