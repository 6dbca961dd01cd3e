//! Recordings of runs that the tools people already use open: a Rerun `.rrd` (with a
//! blueprint laid out like the thesis's figures) and a Foxglove-compatible MCAP, each a
//! [`RecorderPlugin`] as a user's own recording is.
//!
//! The recorders know nothing of the 4S: a run declares its [`Layout`] (signals in groups,
//! bodies to draw) and streams [`Frame`]s and [`Event`]s. Both files are written as the run
//! goes and flushed regularly, so a killed run leaves what it had flushed readable.

mod background;
mod mcap_out;
mod memory;
pub mod read;
pub mod repair;
mod rerun_out;
mod rrd_file;
pub use rerun_out::{SAMPLE, SIM_TIME};

pub use background::{Background, Failed, BATCH, QUEUE};
pub use mcap_out::McapRecorder;
pub use memory::{Memory, Recorded};
pub use rerun_out::RerunRecorder;

use std::path::{Path, PathBuf};
use std::sync::Arc;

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
    /// Where the body's frame stands at rest [m]: the 3D view's camera frames the bodies there.
    pub at: [f32; 3],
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
            at: [0.0; 3],
        }
    }
    pub fn with_mesh(mut self, mesh: Mesh) -> Self {
        self.mesh = Some(mesh);
        self
    }
    /// The body's position at rest [m].
    pub fn at(mut self, at: [f32; 3]) -> Self {
        self.at = at;
        self
    }
    /// The body's points at rest [m]: its mesh's vertices, or its box's corners.
    pub fn points(&self) -> Vec<[f32; 3]> {
        let local: Vec<[f32; 3]> = match &self.mesh {
            Some(m) => m.vertices.clone(),
            None => {
                let h = self.half_size;
                (0..8)
                    .map(|i| std::array::from_fn(|k| if i >> k & 1 == 1 { h[k] } else { -h[k] }))
                    .collect()
            }
        };
        local
            .into_iter()
            .map(|p| std::array::from_fn(|k| p[k] + self.at[k]))
            .collect()
    }
}

/// Where a 3D view's camera stands and what it looks at [m], in the frame of the bodies
/// (y up).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Eye {
    pub position: [f32; 3],
    pub look_target: [f32; 3],
}

impl Eye {
    /// Rerun's vertical field of view of a 3D view (`re_view_spatial`'s `DEFAULT_FOV_Y`) [rad].
    pub const FOV_Y: f32 = 55.0 * std::f32::consts::PI / 180.0;
    /// Seen from the front right (45° between x and z), this far above the bodies' centre
    /// [rad].
    const ELEVATION: f32 = 25.0 * std::f32::consts::PI / 180.0;

    /// The camera that frames `points`: it looks at the centre of their bounding box from 1.3
    /// times the distance at which the box's bounding sphere would touch the view's top and
    /// bottom (and its sides, in a view as wide as high). `None` without points.
    pub fn framing(points: &[[f32; 3]]) -> Option<Eye> {
        let (lo, hi) = points.iter().fold(
            ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
            |(lo, hi), p| {
                (
                    std::array::from_fn(|k| lo[k].min(p[k])),
                    std::array::from_fn(|k| hi[k].max(p[k])),
                )
            },
        );
        if !lo[0].is_finite() {
            return None;
        }
        let centre: [f32; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let radius = (0..3)
            .map(|k| (0.5 * (hi[k] - lo[k])).powi(2))
            .sum::<f32>()
            .sqrt()
            .max(1e-3);
        let distance = 1.3 * radius / (0.5 * Self::FOV_Y).sin();
        let (up, across) = Self::ELEVATION.sin_cos();
        let across = across * std::f32::consts::FRAC_1_SQRT_2;
        let direction = [across, up, across];
        Some(Eye {
            position: std::array::from_fn(|k| centre[k] + distance * direction[k]),
            look_target: centre,
        })
    }

    /// From the eye to its look target [m].
    fn axis(&self) -> [f32; 3] {
        std::array::from_fn(|k| self.look_target[k] - self.position[k])
    }

    /// The eye's distance from its look target [m].
    pub fn distance(&self) -> f32 {
        self.axis().iter().map(|a| a * a).sum::<f32>().sqrt()
    }

    /// The largest angle between the view's axis and a ray from the eye to one of `points`
    /// [rad]: every point is in view while it stays below half the field of view.
    pub fn widest(&self, points: &[[f32; 3]]) -> f32 {
        let axis = self.axis();
        let dot = |a: [f32; 3], b: [f32; 3]| (0..3).map(|k| a[k] * b[k]).sum::<f32>();
        points
            .iter()
            .map(|p| {
                let d: [f32; 3] = std::array::from_fn(|k| p[k] - self.position[k]);
                let cos = dot(d, axis) / (dot(d, d) * dot(axis, axis)).sqrt();
                cos.clamp(-1.0, 1.0).acos()
            })
            .fold(0.0, f32::max)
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

impl Layout {
    /// The 3D view's camera: it frames every body at rest (`None` without bodies).
    pub fn eye(&self) -> Option<Eye> {
        Eye::framing(
            &self
                .bodies
                .iter()
                .flat_map(Body::points)
                .collect::<Vec<_>>(),
        )
    }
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
    /// The outputs' name (the scene's file stem, or `<scene>-<variant>` in a study), used for
    /// the file names.
    pub scene_name: String,
    /// The recording's application (Rerun's application id: the viewer groups recordings by
    /// it) and name: `fours` and the scene for a run, the case and the variant in a study.
    pub application: String,
    pub recording_name: String,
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

/// A measured signal beside the run's, on its own time stamps: `name` in the group of the
/// run's signal it is compared with, so the viewers overlay the two.
#[derive(Clone, Debug, PartialEq)]
pub struct Series<'a> {
    pub group: &'a str,
    pub name: &'a str,
    pub unit: &'a str,
    /// Time stamps [s] on the run's clock.
    pub t: &'a [f64],
    pub values: &'a [f64],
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

/// What went wrong underneath an error, kept as its source.
pub type Cause = Box<dyn std::error::Error + Send + Sync>;

/// A recording that cannot be opened or written, with the error underneath.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{}: {source}", path.display())]
    Open { path: PathBuf, source: Cause },
    #[error("{}: {source}", path.display())]
    Write { path: PathBuf, source: Cause },
}

impl RecordError {
    pub fn open(path: &Path, e: impl Into<Cause>) -> Self {
        RecordError::Open {
            path: path.to_path_buf(),
            source: e.into(),
        }
    }
    /// A write that failed, with every cause in its chain said (an MCAP writer's "I/O
    /// error from writing" says nothing of the full disk underneath it).
    pub fn write(path: &Path, e: impl Into<Cause>) -> Self {
        let e: Cause = e.into();
        let mut text = e.to_string();
        let mut cause = e.source();
        while let Some(c) = cause {
            let c_text = c.to_string();
            if !text.contains(&c_text) {
                text = format!("{text}: {c_text}");
            }
            cause = c.source();
        }
        RecordError::Write {
            path: path.to_path_buf(),
            source: text.into(),
        }
    }

    /// The file at fault.
    pub fn path(&self) -> &Path {
        match self {
            RecordError::Open { path, .. } | RecordError::Write { path, .. } => path,
        }
    }
}

/// Frames between flushes to disk: a killed run loses at most this many, and what its
/// [`Background`] still held (at most `(QUEUE + 2) * BATCH` frames).
pub const FLUSH_EVERY: usize = 4096;

/// A recording a run streams into, one file per run.
pub trait Recorder: Send {
    fn frame(&mut self, f: &Frame) -> Result<(), RecordError>;
    fn event(&mut self, e: &Event) -> Result<(), RecordError>;
    /// A measured signal to show beside the run's (`measured/<name>`); a recorder without a
    /// place for it ignores it.
    fn series(&mut self, s: &Series) -> Result<(), RecordError> {
        let _ = s;
        Ok(())
    }
    /// Writes what is still buffered, closes the file and returns its path.
    fn finish(self: Box<Self>) -> Result<PathBuf, RecordError>;
}

/// What a recorder is opened for: the folder, the run, its layout and the live viewer.
#[derive(Copy, Clone, Debug)]
pub struct Target<'a> {
    pub dir: &'a Path,
    pub info: &'a RunInfo,
    pub layout: &'a Layout,
    /// A Rerun viewer's gRPC proxy URL to stream to as well (`--viewer`).
    pub viewer: Option<&'a str>,
}

impl Target<'_> {
    /// `<dir>/<scene name>.<extension>`.
    pub fn file(&self, extension: &str) -> PathBuf {
        self.dir
            .join(format!("{}.{extension}", self.info.scene_name))
    }
}

/// A kind of recording: a plugin that opens one [`Recorder`] per run. The built-in ones are
/// [`Rrd`] and [`Mcap`]; a user's is added beside them (plugins/signals-csv is one).
pub trait RecorderPlugin: Send + Sync {
    fn name(&self) -> &'static str;
    /// Opens the recorder, failing before anything runs if its file cannot be created.
    fn create(&self, target: &Target) -> Result<Box<dyn Recorder>, RecordError>;
}

/// `<scene>.rrd` for the Rerun viewer, streamed live with `--viewer`.
pub struct Rrd;

impl RecorderPlugin for Rrd {
    fn name(&self) -> &'static str {
        "rrd"
    }
    fn create(&self, t: &Target) -> Result<Box<dyn Recorder>, RecordError> {
        Ok(Box::new(RerunRecorder::create(
            &t.file("rrd"),
            t.info,
            t.layout,
            t.viewer,
        )?))
    }
}

/// `<scene>.mcap` for Foxglove.
pub struct Mcap;

impl RecorderPlugin for Mcap {
    fn name(&self) -> &'static str {
        "mcap"
    }
    fn create(&self, t: &Target) -> Result<Box<dyn Recorder>, RecordError> {
        Ok(Box::new(McapRecorder::create(
            &t.file("mcap"),
            t.info,
            t.layout,
        )?))
    }
}

/// The built-in recordings: `.rrd` and `.mcap`.
pub fn builtin() -> Vec<Arc<dyn RecorderPlugin>> {
    vec![Arc::new(Rrd), Arc::new(Mcap)]
}

/// Every recorder of a run behind one interface.
pub struct Recorders(Vec<Box<dyn Recorder>>);

impl Recorders {
    /// Opens one recorder per plugin in `target.dir`, failing before anything runs if any
    /// cannot be created.
    pub fn create(
        plugins: &[Arc<dyn RecorderPlugin>],
        target: &Target,
    ) -> Result<Self, RecordError> {
        std::fs::create_dir_all(target.dir).map_err(|e| RecordError::open(target.dir, e))?;
        let all = plugins.iter().map(|p| p.create(target));
        Ok(Recorders(all.collect::<Result<_, _>>()?))
    }

    pub fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|r| r.frame(f))
    }

    pub fn event(&mut self, e: &Event) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|r| r.event(e))
    }

    pub fn series(&mut self, s: &Series) -> Result<(), RecordError> {
        self.0.iter_mut().try_for_each(|r| r.series(s))
    }

    /// Writes everything still buffered and closes every file, each one even when another
    /// fails; the first error is returned, else the files (a recorder in memory writes none).
    pub fn finish(self) -> Result<Vec<PathBuf>, RecordError> {
        let closed: Vec<_> = self.0.into_iter().map(|r| r.finish()).collect();
        let files: Result<Vec<PathBuf>, _> = closed.into_iter().collect();
        files.map(|f| {
            f.into_iter()
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
    }
}

/// The scene document shown in the viewers.
pub(crate) fn scene_markdown(info: &RunInfo) -> String {
    format!(
        "# {}\n\n{}\n\nRecorded by {} (git {}).\n\n## Scene as run\n\n```toml\n{}\n```\n",
        info.scene_name, info.description, info.program, info.git_revision, info.scene_toml
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube at (1, 2, 3): the eye looks at its centre from above, every corner lies
    /// inside the half field of view and the farthest beyond half of it, and the eye stands
    /// at 1.3 times the distance at which the cube's bounding sphere (radius √3/2) touches
    /// the view's edges.
    #[test]
    fn framing_puts_the_bounding_sphere_inside_the_view() {
        let cube = Body::new("cube", [0.5; 3], [0; 3]).at([1.0, 2.0, 3.0]);
        let corners = cube.points();
        let eye = Eye::framing(&corners).unwrap();
        assert_eq!(eye.look_target, [1.0, 2.0, 3.0]);
        assert!(eye.position[1] > 2.0);
        let half = 0.5 * Eye::FOV_Y;
        let widest = eye.widest(&corners);
        assert!(widest < half && widest > 0.5 * half, "{widest} rad");
        let touching = 3f32.sqrt() / 2.0 / half.sin();
        assert!((eye.distance() / touching - 1.3).abs() < 1e-5);
        assert_eq!(Eye::framing(&[]), None);
        // On the axis: 0; a point beside the target, at right angles to the axis, at the
        // eye's distance: 45°.
        assert_eq!(eye.widest(&[eye.look_target]), 0.0);
        let (p, t) = (eye.position, eye.look_target);
        let side = [t[0] + (t[2] - p[2]), t[1], t[2] - (t[0] - p[0])];
        let ratio = eye.distance() / ((p[0] - t[0]).powi(2) + (p[2] - t[2]).powi(2)).sqrt();
        let side: [f32; 3] = std::array::from_fn(|k| t[k] + ratio * (side[k] - t[k]));
        assert!((eye.widest(&[side]) - std::f32::consts::FRAC_PI_4).abs() < 1e-4);
    }

    #[test]
    fn a_write_error_says_its_whole_chain() {
        // An MCAP writer's I/O error on a full disk: its own text names no cause.
        let full = std::io::Error::from_raw_os_error(28);
        let e = RecordError::write(Path::new("x.mcap"), mcap::McapError::Io(full));
        let text = e.to_string();
        assert!(
            text.starts_with("x.mcap: I/O error from writing")
                && text.contains("No space left on device"),
            "{text}"
        );
    }
}
