//! Recordings of runs that the tools people already use open: a Rerun `.rrd` (with a
//! blueprint laid out like the thesis's figures) and a Foxglove-compatible MCAP.
//!
//! The recorders know nothing of the 4S: a run declares its [`Layout`] (signals in groups,
//! bodies to draw) and streams [`Frame`]s and [`Event`]s. Both files are written as the run
//! goes and flushed regularly, so a killed run leaves what it had flushed readable.

mod mcap_out;
pub mod read;
mod rerun_out;
pub use rerun_out::{SAMPLE, SIM_TIME};

pub use mcap_out::McapRecorder;
pub use rerun_out::RerunRecorder;

use std::path::{Path, PathBuf};

/// One recorded scalar signal.
#[derive(Clone, Debug, PartialEq)]
pub struct Signal {
    /// Group: one MCAP channel and one Rerun subtree, e.g. `displacement`.
    pub group: &'static str,
    /// Name inside the group, e.g. `x1`.
    pub name: &'static str,
    /// Unit shown in the viewers, e.g. `m`.
    pub unit: &'static str,
}

/// A rigid body drawn in 3D, as a box or as a triangle mesh; its [`Pose`] comes with each
/// frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    pub name: &'static str,
    /// Half extents of the box [m] (when there is no mesh).
    pub half_size: [f32; 3],
    pub color: [u8; 3],
    /// A triangle mesh in the body's frame, drawn instead of the box.
    pub mesh: Option<Mesh>,
}

/// Vertices [m] and triangles (indices into the vertices).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub vertices: Vec<[f32; 3]>,
    pub triangles: Vec<[u32; 3]>,
}

impl Body {
    pub fn new(name: &'static str, half_size: [f32; 3], color: [u8; 3]) -> Self {
        Body {
            name,
            half_size,
            color,
            mesh: None,
        }
    }
    pub fn with_mesh(mut self, mesh: Mesh) -> Self {
        self.mesh = Some(mesh);
        self
    }
}

/// A time-series view of the blueprint: a title and the groups it shows.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    pub title: &'static str,
    pub groups: Vec<&'static str>,
}

impl View {
    pub fn new(title: &'static str, groups: &[&'static str]) -> Self {
        View {
            title,
            groups: groups.to_vec(),
        }
    }
}

/// What a run records.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    pub signals: Vec<Signal>,
    pub bodies: Vec<Body>,
    /// The views, top to bottom, as in the thesis's figures for this kind of scene.
    pub views: Vec<View>,
    /// Draw the phase plane of these two signals (indices into `signals`).
    pub phase_plane: Option<(usize, usize)>,
    /// Springs drawn as lines between two bodies (indices into `bodies`; `None`: the origin).
    pub springs: Vec<Spring>,
}

/// A spring drawn as a line from one body's origin to another's.
#[derive(Clone, Debug, PartialEq)]
pub struct Spring {
    pub name: &'static str,
    pub from: Option<usize>,
    pub to: usize,
    pub color: [u8; 3],
}

impl Spring {
    /// The spring's end points in a frame whose body poses are `bodies` [m].
    pub fn ends(&self, bodies: &[Pose]) -> [[f64; 3]; 2] {
        let at = |i: Option<usize>| i.map_or([0.0; 3], |i| bodies[i].translation);
        [at(self.from), at(Some(self.to))]
    }
}

/// Where a recording comes from: everything needed to explain it without its scene file.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The scene's name (file stem), used for the file names and as the recording name.
    pub scene_name: String,
    pub description: String,
    /// The scene TOML as run, every override applied.
    pub scene_toml: String,
    /// Program name and version.
    pub program: String,
    /// Git revision the program was built from.
    pub git_revision: String,
}

/// One instant: sample index, time and every signal of the layout in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame<'a> {
    pub n: u64,
    /// Simulation time [s].
    pub t: f64,
    pub values: &'a [f64],
    /// Pose of each body of the layout, in order.
    pub bodies: &'a [Pose],
}

/// Where a body is: a translation [m] and a rotation about the rig axis y [rad].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct Pose {
    pub translation: [f64; 3],
    pub angle: f64,
}

impl Pose {
    /// The rotation as a unit quaternion (x, y, z, w).
    pub fn quaternion(&self) -> [f64; 4] {
        let (s, c) = (0.5 * self.angle).sin_cos();
        [0.0, s, 0.0, c]
    }
}

/// Severity of an event.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warning,
    Error,
}

/// A text event on the same timelines: a switch, a clutch lock or slip, a limit.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub n: u64,
    pub t: f64,
    pub level: Level,
    pub text: String,
}

#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{path}: {message}")]
    Open { path: PathBuf, message: String },
    #[error("{path}: {message}")]
    Write { path: PathBuf, message: String },
}

impl RecordError {
    pub(crate) fn open(path: &Path, e: impl std::fmt::Display) -> Self {
        RecordError::Open {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
    pub(crate) fn write(path: &Path, e: impl std::fmt::Display) -> Self {
        RecordError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }
}

/// Frames between flushes to disk: a killed run loses at most this many.
pub const FLUSH_EVERY: usize = 4096;

/// Both recorders behind one interface.
pub struct Recorders {
    pub rerun: Option<RerunRecorder>,
    pub mcap: Option<McapRecorder>,
}

impl Recorders {
    /// Opens `<dir>/<scene>.rrd` and `<dir>/<scene>.mcap`, failing before anything runs if
    /// either cannot be created; `viewer` also streams the Rerun recording live to it.
    pub fn create(
        dir: &Path,
        info: &RunInfo,
        layout: &Layout,
        viewer: Option<&str>,
    ) -> Result<Self, RecordError> {
        std::fs::create_dir_all(dir).map_err(|e| RecordError::open(dir, e))?;
        let rrd = dir.join(format!("{}.rrd", info.scene_name));
        let mcap = dir.join(format!("{}.mcap", info.scene_name));
        Ok(Recorders {
            rerun: Some(RerunRecorder::create(&rrd, info, layout, viewer)?),
            mcap: Some(McapRecorder::create(&mcap, info, layout)?),
        })
    }

    pub fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
        if let Some(r) = &mut self.rerun {
            r.frame(f)?;
        }
        if let Some(m) = &mut self.mcap {
            m.frame(f)?;
        }
        Ok(())
    }

    pub fn event(&mut self, e: &Event) -> Result<(), RecordError> {
        if let Some(r) = &mut self.rerun {
            r.event(e)?;
        }
        if let Some(m) = &mut self.mcap {
            m.event(e)?;
        }
        Ok(())
    }

    /// Writes everything still buffered and closes both files.
    pub fn finish(self) -> Result<Vec<PathBuf>, RecordError> {
        let mut paths = vec![];
        if let Some(r) = self.rerun {
            paths.push(r.finish()?);
        }
        if let Some(m) = self.mcap {
            paths.push(m.finish()?);
        }
        Ok(paths)
    }
}

/// The scene document shown in the viewers.
pub(crate) fn scene_markdown(info: &RunInfo) -> String {
    format!(
        "# {}\n\n{}\n\nRecorded by {} (git {}).\n\n## Scene as run\n\n```toml\n{}\n```\n",
        info.scene_name, info.description, info.program, info.git_revision, info.scene_toml
    )
}
