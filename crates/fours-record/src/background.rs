//! The recorders on a thread of their own. A run hands its frames and events over a bounded
//! queue in batches and goes on: encoding and compressing them then costs the run's loop
//! nothing while a core is free, and memory stays bounded, because a full queue makes the run
//! wait. Batches, not single frames, because each hand-over may wake the thread: once a
//! frame, that wake-up was a tenth of a recorded rig run.

use crate::{Event, Frame, Pose, RecordError, Recorders, Series};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, SyncSender};
use std::sync::Arc;
use std::thread::JoinHandle;

/// Frames in a batch: the run hands one over when it holds this many, or four times as many
/// writes of any kind (events between frames).
pub const BATCH: usize = 64;

/// The most batches the queue holds: with [`BATCH`], a few hundred kB of frames of a few
/// dozen signals.
pub const QUEUE: usize = 16;

/// Writes to run on the thread, in order, owning their data so that the run's buffers are
/// free again at once: the frames' values and poses end to end, so that a batch costs three
/// allocations, not three per frame.
#[derive(Default)]
struct Batch {
    items: Vec<Item>,
    values: Vec<f64>,
    bodies: Vec<Pose>,
    frames: usize,
}

enum Item {
    /// A frame whose values and poses are the batch's next `values` and `bodies`.
    Frame {
        n: u64,
        t: f64,
        values: usize,
        bodies: usize,
    },
    Event(Event),
    /// Boxed: a series is rare, and the items stay small.
    Series(Box<OwnedSeries>),
}

/// A [`Series`] owning its data.
struct OwnedSeries {
    group: String,
    name: String,
    unit: String,
    t: Vec<f64>,
    values: Vec<f64>,
}

impl Batch {
    fn frame(&mut self, f: &Frame) {
        if self.frames == 0 {
            // Room for the whole batch at once, not grown frame by frame.
            self.items.reserve(BATCH);
            self.values.reserve(BATCH * f.values.len());
            self.bodies.reserve(BATCH * f.bodies.len());
        }
        self.items.push(Item::Frame {
            n: f.n,
            t: f.t,
            values: f.values.len(),
            bodies: f.bodies.len(),
        });
        self.values.extend_from_slice(f.values);
        self.bodies.extend_from_slice(f.bodies);
        self.frames += 1;
    }

    /// Writes the batch in order, up to its first error.
    fn write(&self, r: &mut Recorders) -> Result<(), RecordError> {
        let (mut v, mut b) = (0, 0);
        for item in &self.items {
            match item {
                Item::Frame {
                    n,
                    t,
                    values,
                    bodies,
                } => {
                    r.frame(&Frame {
                        n: *n,
                        t: *t,
                        values: &self.values[v..v + values],
                        bodies: &self.bodies[b..b + bodies],
                    })?;
                    v += values;
                    b += bodies;
                }
                Item::Event(e) => r.event(e)?,
                Item::Series(s) => r.series(&Series {
                    group: &s.group,
                    name: &s.name,
                    unit: &s.unit,
                    t: &s.t,
                    values: &s.values,
                })?,
            }
        }
        Ok(())
    }
}

/// The recorders and the first error they met, as the thread hands them back.
type Written = (Recorders, Option<RecordError>);

/// [`Recorders`] writing on a thread of their own, made by [`Recorders::in_background`]. A
/// write that fails there is returned by a later call here; the writes after it are
/// dropped, as a run stops writing at its first error.
pub struct Background {
    /// `None` only while it is dropped.
    queue: Option<SyncSender<Batch>>,
    /// What is not handed over yet.
    pending: Batch,
    /// Set by the thread at its first error, so that a call here sees it without waiting.
    failed: Arc<AtomicBool>,
    /// `None` once stopped.
    thread: Option<JoinHandle<Written>>,
}

impl Recorders {
    /// Moves the recorders onto a thread of their own.
    pub fn in_background(self) -> Background {
        let (queue, batches) = sync_channel::<Batch>(QUEUE);
        let failed = Arc::new(AtomicBool::new(false));
        let flag = failed.clone();
        let mut recorders = self;
        let thread = std::thread::Builder::new()
            .name("fours-recorders".into())
            .spawn(move || {
                let mut error = None;
                for batch in batches {
                    // After an error, the queue is still emptied: the run must never wait on it.
                    if error.is_none() {
                        if let Err(e) = batch.write(&mut recorders) {
                            error = Some(e);
                            flag.store(true, Ordering::Release);
                        }
                    }
                }
                (recorders, error)
            })
            .expect("the recorders' thread starts");
        Background {
            queue: Some(queue),
            pending: Batch::default(),
            failed,
            thread: Some(thread),
        }
    }
}

impl Background {
    pub fn frame(&mut self, f: &Frame) -> Result<(), Failed> {
        self.check()?;
        self.pending.frame(f);
        self.hand_over_if_full()
    }

    pub fn event(&mut self, e: Event) -> Result<(), Failed> {
        self.check()?;
        self.pending.items.push(Item::Event(e));
        self.hand_over_if_full()
    }

    pub fn series(&mut self, s: &Series) -> Result<(), Failed> {
        self.check()?;
        self.pending.items.push(Item::Series(Box::new(OwnedSeries {
            group: s.group.to_owned(),
            name: s.name.to_owned(),
            unit: s.unit.to_owned(),
            t: s.t.to_vec(),
            values: s.values.to_vec(),
        })));
        self.hand_over_if_full()
    }

    /// Says that an earlier write failed (then [`Background::stop`] gives its error).
    fn check(&self) -> Result<(), Failed> {
        if self.failed.load(Ordering::Acquire) {
            return Err(Failed);
        }
        Ok(())
    }

    fn hand_over_if_full(&mut self) -> Result<(), Failed> {
        if self.pending.frames >= BATCH || self.pending.items.len() >= 4 * BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Queues what is pending, waiting while the queue is full.
    fn hand_over(&mut self) -> Result<(), Failed> {
        let batch = std::mem::take(&mut self.pending);
        // A closed queue is a thread that panicked: `stop` passes the panic on.
        let queue = self.queue.as_ref().ok_or(Failed)?;
        queue.send(batch).map_err(|_| Failed)
    }

    /// Waits until everything queued is written and gives the recorders back, still to be
    /// finished, with the first error they met. A panic in a recorder is passed on here.
    pub fn stop(mut self) -> Written {
        match self.join() {
            Some(Ok(written)) => written,
            Some(Err(panic)) => std::panic::resume_unwind(panic),
            None => unreachable!("stopped once: `stop` takes the value"),
        }
    }

    fn join(&mut self) -> Option<std::thread::Result<Written>> {
        if !self.pending.items.is_empty() {
            let _ = self.hand_over();
        }
        self.queue = None;
        self.thread.take().map(JoinHandle::join)
    }
}

/// A run that ends without [`Background::stop`] (a panic unwinding through it) still waits
/// for what it queued and drops the recorders here, as it would have without the thread.
impl Drop for Background {
    fn drop(&mut self) {
        let _ = self.join();
    }
}

/// A write on the recorders' thread failed: [`Background::stop`] gives the error.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Failed;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Level, Pose, Recorder};
    use std::path::{Path, PathBuf};
    use std::sync::Mutex;

    /// Keeps what it is given in a shared log; fails the write of frame `fail_at`.
    struct Log {
        log: Arc<Mutex<Vec<String>>>,
        fail_at: Option<u64>,
    }

    impl Recorder for Log {
        fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
            if self.fail_at == Some(f.n) {
                return Err(RecordError::write(Path::new("log"), "disk full"));
            }
            let line = format!("frame {} {} {:?} {:?}", f.n, f.t, f.values, f.bodies);
            self.log.lock().unwrap().push(line);
            Ok(())
        }
        fn event(&mut self, e: &Event) -> Result<(), RecordError> {
            self.log
                .lock()
                .unwrap()
                .push(format!("event {} {}", e.n, e.text));
            Ok(())
        }
        fn series(&mut self, s: &Series) -> Result<(), RecordError> {
            let line = format!("series {}/{} {:?} {:?}", s.group, s.name, s.t, s.values);
            self.log.lock().unwrap().push(line);
            Ok(())
        }
        fn finish(self: Box<Self>) -> Result<PathBuf, RecordError> {
            self.log.lock().unwrap().push("finished".into());
            Ok(PathBuf::from("log"))
        }
    }

    fn recorders(fail_at: Option<u64>) -> (Recorders, Arc<Mutex<Vec<String>>>) {
        let log = Arc::new(Mutex::new(vec![]));
        let r = Log {
            log: log.clone(),
            fail_at,
        };
        (Recorders(vec![Box::new(r)]), log)
    }

    /// What [`feed`] writes into: the recorders called directly, or in the background.
    trait Sink {
        fn frame(&mut self, f: &Frame) -> bool;
        fn event(&mut self, e: Event) -> bool;
        fn series(&mut self, s: &Series) -> bool;
    }
    impl Sink for Recorders {
        fn frame(&mut self, f: &Frame) -> bool {
            Recorders::frame(self, f).is_ok()
        }
        fn event(&mut self, e: Event) -> bool {
            Recorders::event(self, &e).is_ok()
        }
        fn series(&mut self, s: &Series) -> bool {
            Recorders::series(self, s).is_ok()
        }
    }
    impl Sink for Background {
        fn frame(&mut self, f: &Frame) -> bool {
            Background::frame(self, f).is_ok()
        }
        fn event(&mut self, e: Event) -> bool {
            Background::event(self, e).is_ok()
        }
        fn series(&mut self, s: &Series) -> bool {
            Background::series(self, s).is_ok()
        }
    }

    /// Three full queues' frames.
    const FRAMES: usize = 3 * QUEUE * BATCH;

    /// Events at frame 5: more than a batch holds.
    const BURST: usize = 5 * BATCH;

    /// Frames, events and a series, several times the queue's length of them, until a write
    /// is refused; the sample number where it was, or the count of frames.
    fn feed(into: &mut impl Sink) -> u64 {
        let frames = FRAMES as u64;
        for n in 0..frames {
            let t = n as f64 * 0.25;
            let values = [t, -t, n as f64];
            let pose = Pose {
                translation: [1.0, 2.0, t],
                angle: 0.5 * t,
            };
            let f = Frame {
                n,
                t,
                values: &values,
                bodies: &[pose],
            };
            if !into.frame(&f) {
                return n;
            }
            // One event every 7 frames, and at frame 5 a burst that fills a batch by itself.
            let events = match n {
                5 => BURST,
                n if n % 7 == 0 => 1,
                _ => 0,
            };
            for k in 0..events {
                let e = Event {
                    n,
                    t,
                    level: Level::Info,
                    text: format!("switch {n}.{k}"),
                };
                if !into.event(e) {
                    return n;
                }
            }
        }
        into.series(&Series {
            group: "displacement",
            name: "x1",
            unit: "m",
            t: &[0.0, 1.0],
            values: &[3.0, 4.0],
        });
        frames
    }

    #[test]
    fn writes_what_the_recorders_write_in_the_same_order() {
        let (mut direct, by_hand) = recorders(None);
        feed(&mut direct);
        direct.finish().unwrap();

        let (r, queued) = recorders(None);
        let mut b = r.in_background();
        feed(&mut b);
        let (r, error) = b.stop();
        assert!(error.is_none());
        assert_eq!(r.finish().unwrap(), [PathBuf::from("log")]);
        let (a, b) = (by_hand.lock().unwrap(), queued.lock().unwrap());
        assert_eq!(a.len(), FRAMES + FRAMES.div_ceil(7) + BURST + 2);
        assert_eq!(*a, *b);
    }

    /// A batch goes over at its 64th frame, not before.
    #[test]
    fn a_batch_goes_over_at_its_last_frame() {
        let (r, _) = recorders(None);
        let mut b = r.in_background();
        for n in 0..BATCH as u64 {
            assert_eq!(b.pending.frames, n as usize);
            let f = Frame {
                n,
                t: 0.0,
                values: &[1.0],
                bodies: &[],
            };
            b.frame(&f).unwrap();
        }
        assert!(b.pending.items.is_empty() && b.pending.values.is_empty());
        assert!(b.stop().1.is_none());
    }

    /// Events with no frames between them are handed over in batches too: what the run
    /// holds stays bounded.
    #[test]
    fn events_alone_are_handed_over_in_bounded_batches() {
        let (r, log) = recorders(None);
        let mut b = r.in_background();
        for n in 0..(10 * BATCH) as u64 {
            let e = Event {
                n,
                t: 0.0,
                level: Level::Info,
                text: String::new(),
            };
            b.event(e).unwrap();
            assert!(b.pending.items.len() < 4 * BATCH);
        }
        let (r, error) = b.stop();
        assert!(error.is_none());
        r.finish().unwrap();
        assert_eq!(log.lock().unwrap().len(), 10 * BATCH + 1);
    }

    /// Dropped without `stop` (a run unwinding from a panic), it still writes what it had
    /// queued before the drop returns.
    #[test]
    fn dropped_it_writes_what_it_had_queued() {
        let (r, log) = recorders(None);
        let mut b = r.in_background();
        let frames = feed(&mut b);
        drop(b);
        let log = log.lock().unwrap();
        let written = log.iter().filter(|l| l.starts_with("frame")).count();
        assert_eq!(written as u64, frames);
        assert!(log.last().unwrap().starts_with("series"), "not finished");
    }

    /// The frame that fails is the last one written; a later call says so, `stop` gives the
    /// error, and the recorders are still there to be finished.
    #[test]
    fn a_failed_write_comes_back_and_the_recorders_can_still_be_finished() {
        let (r, log) = recorders(Some(100));
        let mut b = r.in_background();
        let stopped_at = feed(&mut b);
        // The thread fails at frame 100, in a batch handed over once full, while the run has
        // gone on: the run learns of it no earlier than the frame after that batch and no
        // later than the batches up to the failed one's, a full queue behind it and the one
        // it blocks sending.
        let failed_batch = 100 / BATCH as u64;
        let (first, last) = ((failed_batch + 1), (failed_batch + QUEUE as u64 + 2));
        assert!(
            (first * BATCH as u64..=last * BATCH as u64).contains(&stopped_at),
            "{stopped_at}"
        );
        let (r, error) = b.stop();
        assert_eq!(error.unwrap().to_string(), "log: disk full");
        r.finish().unwrap();
        let log = log.lock().unwrap();
        let frames: Vec<_> = log.iter().filter(|l| l.starts_with("frame")).collect();
        assert_eq!(
            frames.len(),
            100,
            "frames 0..100, none after the failed one"
        );
        assert_eq!(log.last().unwrap(), "finished");
    }
}
