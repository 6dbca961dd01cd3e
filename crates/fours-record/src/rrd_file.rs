//! The `.rrd` file itself, written by Rerun's own encoder inside the stream's sink (rather
//! than the SDK's file-writer thread), so that a write error comes back with its cause (a full
//! disk says "No space left on device") and a message that did not fit is cut off again: the
//! file stays whole up to the last message it took, and its footer is still written when it
//! closes.

use crate::Cause;
use re_log_encoding::{Encoder, EncodingOptions};
use rerun::external::re_build_info::CrateVersion;
use rerun::log::LogMsg;
use rerun::sink::{LogSink, SinkFlushError};
use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Duration;

/// A file that takes each write whole or not at all: a failed `write_all` (the encoder writes
/// one message per call) is truncated away, so the file ends after the last whole message.
pub(crate) struct Whole {
    file: File,
    len: u64,
}

impl Whole {
    pub(crate) fn create(path: &Path) -> std::io::Result<Self> {
        Ok(Whole {
            file: File::create(path)?,
            len: 0,
        })
    }

    pub(crate) fn into_file(self) -> File {
        self.file
    }
}

impl Write for Whole {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.write_all(buf).map(|()| buf.len())
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match self.file.write_all(buf) {
            Ok(()) => {
                self.len += buf.len() as u64;
                Ok(())
            }
            Err(e) => {
                let _ = self.file.set_len(self.len);
                let _ = self.file.seek(SeekFrom::Start(self.len));
                Err(e)
            }
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// An encoder onto a [`Whole`] file, as Rerun's own file sink encodes.
pub(crate) fn encoder(path: &Path) -> Result<Encoder<Whole>, Cause> {
    let file = Whole::create(path)?;
    Ok(Encoder::new_eager(
        CrateVersion::LOCAL,
        EncodingOptions::PROTOBUF_COMPRESSED,
        file,
    )?)
}

struct State {
    encoder: Option<Encoder<Whole>>,
    /// The first write error, until it is taken.
    error: Option<Cause>,
    /// Whether a write failed: later messages are dropped.
    failed: bool,
}

impl State {
    fn fail(&mut self, e: Cause) {
        self.failed = true;
        self.error.get_or_insert(e);
    }
}

/// The sink of a run's `.rrd`: shared between the recording stream (which sends) and the
/// recorder (which reads its error and closes it).
#[derive(Clone)]
pub(crate) struct RrdFile {
    path: PathBuf,
    state: Arc<Mutex<State>>,
}

impl RrdFile {
    pub(crate) fn create(path: &Path) -> Result<Self, Cause> {
        Ok(RrdFile {
            path: path.to_path_buf(),
            state: Arc::new(Mutex::new(State {
                encoder: Some(encoder(path)?),
                error: None,
                failed: false,
            })),
        })
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The first write error, taken (the file still drops later messages and is closed by
    /// [`RrdFile::close`]).
    pub(crate) fn take_error(&self) -> Option<Cause> {
        self.lock().error.take()
    }

    /// Writes the footer and closes the file; the first error of the whole file is returned.
    pub(crate) fn close(&self) -> Result<(), Cause> {
        let mut state = self.lock();
        let first = state.error.take();
        let closed = match state.encoder.take() {
            None => Ok(()),
            Some(mut e) => e
                .finish()
                .and_then(|()| e.flush_blocking())
                .and_then(|()| e.into_inner())
                .map_err(|e| Cause::from(e))
                .and_then(|w| w.into_file().sync_all().map_err(Cause::from)),
        };
        match first {
            Some(e) => Err(e),
            None => closed,
        }
    }

    pub(crate) fn path(&self) -> &Path {
        &self.path
    }
}

impl LogSink for RrdFile {
    fn send(&self, msg: LogMsg) {
        let mut state = self.lock();
        if state.failed {
            return;
        }
        if let Some(e) = state.encoder.as_mut() {
            if let Err(err) = e.append(&msg) {
                state.fail(err.into());
            }
        }
    }

    fn flush_blocking(&self, _timeout: Duration) -> Result<(), SinkFlushError> {
        let mut state = self.lock();
        if state.failed {
            return Err(SinkFlushError::failed(format!(
                "{}: an earlier write failed",
                self.path.display()
            )));
        }
        if let Some(e) = state.encoder.as_mut() {
            if let Err(err) = e.flush_blocking() {
                let text = err.to_string();
                state.fail(err.into());
                return Err(SinkFlushError::failed(text));
            }
        }
        Ok(())
    }

    fn defers_finalization_to_shutdown(&self) -> bool {
        true
    }
}
