//! A recording kept in memory, for a program that runs scenes in-process (the Python package's
//! `signals="all"` and its events): every frame's signals and every event, no file.

use crate::{Event, Frame, RecordError, Recorder, RecorderPlugin, Signal, Target};
use std::path::PathBuf;
use std::sync::{Arc, Mutex};

/// What a run recorded: one column per signal of its layout, a value per frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recorded {
    pub signals: Vec<Signal>,
    /// The frames' sample numbers.
    pub n: Vec<u64>,
    /// The frames' times [s].
    pub t: Vec<f64>,
    /// `columns[k][frame]` is signal k's value, in its unit.
    pub columns: Vec<Vec<f64>>,
    pub events: Vec<Event>,
}

/// The plugin; [`Memory::take`] gives the last finished run's recording.
#[derive(Clone, Default)]
pub struct Memory(Arc<Mutex<Recorded>>);

impl Memory {
    pub fn take(&self) -> Recorded {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(|p| p.into_inner()))
    }
}

impl RecorderPlugin for Memory {
    fn name(&self) -> &'static str {
        "memory"
    }
    fn create(&self, t: &Target) -> Result<Box<dyn Recorder>, RecordError> {
        let signals = t.layout.signals.clone();
        Ok(Box::new(MemoryRecorder {
            into: self.0.clone(),
            run: Recorded {
                columns: vec![vec![]; signals.len()],
                signals,
                ..Recorded::default()
            },
        }))
    }
}

struct MemoryRecorder {
    into: Arc<Mutex<Recorded>>,
    run: Recorded,
}

impl Recorder for MemoryRecorder {
    fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
        self.run.n.push(f.n);
        self.run.t.push(f.t);
        for (c, v) in self.run.columns.iter_mut().zip(f.values) {
            c.push(*v);
        }
        Ok(())
    }
    fn event(&mut self, e: &Event) -> Result<(), RecordError> {
        self.run.events.push(e.clone());
        Ok(())
    }
    /// No file: the empty path.
    fn finish(self: Box<Self>) -> Result<PathBuf, RecordError> {
        *self.into.lock().unwrap_or_else(|p| p.into_inner()) = self.run;
        Ok(PathBuf::new())
    }
}
