//! The Rerun `.rrd` recorder: timelines `sim_time` (s) and `sample` (index), one entity per
//! signal under `/signals/<group>/<name>`, events under `/events`, bodies under `/rig`, the
//! scene under `/scene`, and a blueprint of time-series views.

use crate::rrd_file::RrdFile;
use crate::{
    scene_markdown, Event, Frame, Layout, Level, Pose, RecordError, Recorder, RunInfo, Series,
    FLUSH_EVERY,
};
use rerun::blueprint::components::Eye3DKind;
use rerun::blueprint::{
    Blueprint, BlueprintActivation, ContainerLike, Horizontal, Spatial2DView, Spatial3DView,
    TextDocumentView, TextLogView, TimeSeriesView, Vertical,
};
use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
use rerun::external::re_uri::RedapUri;
use rerun::log::LogMsg;
use rerun::sink::{GrpcSink, LogSink};
use rerun::{RecordingStream, RecordingStreamBuilder, TimeColumn};
use std::path::{Path, PathBuf};

/// Name of the simulation-time timeline [s].
pub const SIM_TIME: &str = "sim_time";
/// Name of the controller's sample-index timeline.
pub const SAMPLE: &str = "sample";

pub struct RerunRecorder {
    path: PathBuf,
    file: RrdFile,
    rec: RecordingStream,
    layout: Layout,
    n: Vec<i64>,
    t: Vec<f64>,
    values: Vec<Vec<f64>>,
    bodies: Vec<Vec<Pose>>,
    /// The whole phase-plane trajectory, drawn at the end (as many points as rows kept).
    trajectory: Vec<[f32; 2]>,
}

impl RerunRecorder {
    /// Records into `path`, and streams live to the viewer at `viewer` (a gRPC proxy URL such
    /// as `rerun+http://127.0.0.1:9876/proxy`) when given.
    pub fn create(
        path: &Path,
        info: &RunInfo,
        layout: &Layout,
        viewer: Option<&str>,
    ) -> Result<Self, RecordError> {
        let file = RrdFile::create(path).map_err(|e| RecordError::open(path, e))?;
        // An application id has no dots (Rerun would rename it with a hash): fig-4-20-….
        let app = rerun::ApplicationId::new_or_unknown(info.application.replace('.', "-"));
        let builder = RecordingStreamBuilder::new(app).recording_name(info.recording_name.clone());
        let rec = match viewer {
            None => builder.set_sinks(vec![Box::new(file.clone()) as Box<dyn LogSink>]),
            Some(url) => {
                let bad = |m: String| RecordError::open(Path::new(url), m);
                let uri: RedapUri = url
                    .parse()
                    .map_err(|e| bad(format!("not a viewer URL: {e}")))?;
                let RedapUri::Proxy(proxy) = uri else {
                    return Err(bad(
                        "not a viewer's proxy URL (rerun+http://HOST:PORT/proxy)".into(),
                    ));
                };
                let sinks: Vec<Box<dyn LogSink>> =
                    vec![Box::new(file.clone()), Box::new(GrpcSink::new(proxy))];
                builder.set_sinks(sinks)
            }
        }
        .map_err(|e| RecordError::open(path, e))?;
        let w = |e: rerun::RecordingStreamError| RecordError::write(path, e);
        rec.log_static(
            "scene",
            &rerun::TextDocument::new(scene_markdown(info))
                .with_media_type(rerun::MediaType::markdown()),
        )
        .map_err(w)?;
        for s in &layout.signals {
            rec.log_static(
                entity(s.group, s.name),
                &rerun::SeriesLines::new().with_names([format!("{} [{}]", s.name, s.unit)]),
            )
            .map_err(w)?;
        }
        if !layout.bodies.is_empty() {
            // The bodies stand along y (the rig's axis): the 3D view opens with y up.
            rec.log_static("rig", &rerun::ViewCoordinates::RIGHT_HAND_Y_UP())
                .map_err(w)?;
        }
        for b in &layout.bodies {
            let color = rerun::Color::from_rgb(b.color[0], b.color[1], b.color[2]);
            let path = format!("rig/{}", b.name);
            match &b.mesh {
                Some(m) => rec.log_static(
                    path,
                    &rerun::Mesh3D::new(m.vertices.iter().copied())
                        .with_triangle_indices(
                            m.triangles.iter().map(|t| rerun::TriangleIndices::from(*t)),
                        )
                        .with_albedo_factor(rerun::components::AlbedoFactor::from(
                            rerun::datatypes::Rgba32::from_rgb(b.color[0], b.color[1], b.color[2]),
                        )),
                ),
                None => rec.log_static(
                    path,
                    &rerun::Boxes3D::from_half_sizes([b.half_size]).with_colors([color]),
                ),
            }
            .map_err(w)?;
        }
        send_blueprint(&rec, layout).map_err(w)?;
        Ok(RerunRecorder {
            path: path.to_path_buf(),
            file,
            rec,
            layout: layout.clone(),
            n: Vec::with_capacity(FLUSH_EVERY),
            t: Vec::with_capacity(FLUSH_EVERY),
            values: vec![Vec::with_capacity(FLUSH_EVERY); layout.signals.len()],
            bodies: vec![Vec::with_capacity(FLUSH_EVERY); layout.bodies.len()],
            trajectory: vec![],
        })
    }

    /// Sends the buffered frames as columns and flushes them to disk.
    fn flush(&mut self) -> Result<(), RecordError> {
        if self.n.is_empty() {
            return Ok(());
        }
        let w = |e: rerun::RecordingStreamError| RecordError::write(&self.path, e);
        let times = || {
            [
                TimeColumn::new_sequence(SAMPLE, self.n.iter().copied()),
                TimeColumn::new_duration_secs(SIM_TIME, self.t.iter().copied()),
            ]
        };
        for (s, col) in self.layout.signals.iter().zip(&self.values) {
            let columns = rerun::Scalars::new(col.iter().copied())
                .columns_of_unit_batches()
                .map_err(|e| RecordError::write(&self.path, e))?;
            self.rec
                .send_columns(entity(s.group, s.name), times(), columns)
                .map_err(w)?;
        }
        for (b, col) in self.layout.bodies.iter().zip(&self.bodies) {
            let columns = rerun::Transform3D::update_fields()
                .with_many_translation(col.iter().map(|p| p.translation.map(|v| v as f32)))
                .with_many_quaternion(col.iter().map(|p| {
                    let q = p.quaternion();
                    rerun::Quaternion::from_xyzw([
                        q[0] as f32,
                        q[1] as f32,
                        q[2] as f32,
                        q[3] as f32,
                    ])
                }))
                .columns_of_unit_batches()
                .map_err(|e| RecordError::write(&self.path, e))?;
            self.rec
                .send_columns(format!("rig/{}", b.name), times(), columns)
                .map_err(w)?;
        }
        for sp in &self.layout.springs {
            let strips: Vec<Vec<[f32; 3]>> = self
                .bodies_rows()
                .map(|poses| {
                    sp.ends(&poses)
                        .iter()
                        .map(|p| p.map(|v| v as f32))
                        .collect()
                })
                .collect();
            let columns = rerun::LineStrips3D::update_fields()
                .with_strips(strips)
                .columns_of_unit_batches()
                .map_err(|e| RecordError::write(&self.path, e))?;
            self.rec
                .send_columns(format!("rig/springs/{}", sp.name), times(), columns)
                .map_err(w)?;
        }
        if let Some((x, y)) = self.layout.phase_plane {
            let pts: Vec<[f32; 2]> = self.values[x]
                .iter()
                .zip(&self.values[y])
                .map(|(a, b)| [*a as f32, *b as f32])
                .collect();
            self.trajectory.extend_from_slice(&pts);
            let columns = rerun::Points2D::update_fields()
                .with_positions(pts.iter().map(|p| rerun::Position2D::new(p[0], p[1])))
                .columns_of_unit_batches()
                .map_err(|e| RecordError::write(&self.path, e))?;
            self.rec
                .send_columns("phase", times(), columns)
                .map_err(w)?;
        }
        self.n.clear();
        self.t.clear();
        self.values.iter_mut().for_each(Vec::clear);
        self.bodies.iter_mut().for_each(Vec::clear);
        self.sync()
    }

    /// Flushes the stream into the file; a write error comes with its cause.
    fn sync(&self) -> Result<(), RecordError> {
        let flushed = self.rec.flush_blocking();
        if let Some(e) = self.file.take_error() {
            return Err(RecordError::write(&self.path, e));
        }
        flushed.map_err(|e| RecordError::write(&self.path, e))
    }

    /// The buffered body poses, row by row.
    fn bodies_rows(&self) -> impl Iterator<Item = Vec<Pose>> + '_ {
        (0..self.n.len()).map(|r| self.bodies.iter().map(|col| col[r]).collect())
    }

    /// Flushes the buffered rows and the phase-plane trajectory, and closes the file with
    /// its footer, after a write error too (the file then ends with its last whole message).
    fn close(mut self) -> Result<PathBuf, RecordError> {
        let written = self.flush().and_then(|()| {
            if self.trajectory.is_empty() {
                return Ok(());
            }
            // Static, so the phase-plane view shows the whole trajectory at any time.
            let strip = rerun::LineStrips2D::new([std::mem::take(&mut self.trajectory)]);
            self.rec
                .log_static("phase/trajectory", &strip)
                .map_err(|e| RecordError::write(&self.path, e))?;
            self.sync()
        });
        drop(self.rec);
        let closed = self
            .file
            .close()
            .map_err(|e| RecordError::write(self.file.path(), e));
        written.and(closed).map(|()| self.path)
    }
}

impl Recorder for RerunRecorder {
    fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
        self.n.push(f.n as i64);
        self.t.push(f.t);
        for (col, v) in self.values.iter_mut().zip(f.values) {
            col.push(*v);
        }
        for (col, p) in self.bodies.iter_mut().zip(f.bodies) {
            col.push(*p);
        }
        if self.n.len() >= FLUSH_EVERY {
            self.flush()?;
        }
        Ok(())
    }

    fn event(&mut self, e: &Event) -> Result<(), RecordError> {
        self.rec.set_time_sequence(SAMPLE, e.n as i64);
        self.rec.set_duration_secs(SIM_TIME, e.t);
        let level = match e.level {
            Level::Info => rerun::TextLogLevel::INFO,
            Level::Warning => rerun::TextLogLevel::WARN,
            Level::Error => rerun::TextLogLevel::ERROR,
        };
        self.rec
            .log(
                "events",
                &rerun::TextLog::new(e.text.clone()).with_level(level),
            )
            .map_err(|err| RecordError::write(&self.path, err))
    }

    /// Under `/signals/<group>/measured/<name>`, so the group's view overlays it; on the
    /// `sim_time` timeline only (it has no sample index).
    fn series(&mut self, s: &Series) -> Result<(), RecordError> {
        let w = |e: rerun::RecordingStreamError| RecordError::write(&self.path, e);
        let path = format!("signals/{}/measured/{}", s.group, s.name);
        self.rec
            .log_static(
                path.as_str(),
                &rerun::SeriesLines::new()
                    .with_names([format!("measured {} [{}]", s.name, s.unit)]),
            )
            .map_err(w)?;
        let columns = rerun::Scalars::new(s.values.iter().copied())
            .columns_of_unit_batches()
            .map_err(|e| RecordError::write(&self.path, e))?;
        self.rec
            .send_columns(
                path.as_str(),
                [TimeColumn::new_duration_secs(SIM_TIME, s.t.iter().copied())],
                columns,
            )
            .map_err(w)
    }

    fn finish(self: Box<Self>) -> Result<PathBuf, RecordError> {
        self.close()
    }
}

fn entity(group: &str, name: &str) -> String {
    format!("signals/{group}/{name}")
}

/// Sends the blueprint of `layout`, its 3D view's camera framing the bodies.
///
/// Rerun's Rust `Spatial3DView` cannot take an `EyeControls3D` (its properties are
/// crate-private), so the blueprint is serialised into a stream in memory and the eye joins
/// its store as one more chunk at `view/<id>/EyeControls3D`, where the viewer and the Python
/// SDK put it, before the activation command.
fn send_blueprint(rec: &RecordingStream, layout: &Layout) -> rerun::RecordingStreamResult<()> {
    let Some(app) = rec.store_info().map(|i| i.application_id().clone()) else {
        return Ok(()); // a disabled stream
    };
    let (blueprint, rig) = blueprint(layout);
    let (capture, captured) = RecordingStreamBuilder::new(app.clone())
        .send_properties(false)
        .memory()?;
    blueprint.send(
        &capture,
        BlueprintActivation {
            make_active: true,
            make_default: true,
        },
    )?;
    let mut msgs = captured.take();
    let Some(activation) = msgs.iter().find_map(|m| match m {
        LogMsg::BlueprintActivationCommand(c) => Some(c.clone()),
        _ => None,
    }) else {
        return Ok(());
    };
    let id = activation.blueprint_id.clone();
    // The blueprint store's own messages: its store info first, as `send_blueprint` needs.
    msgs.retain(|m| m.store_id() == &id && !matches!(m, LogMsg::BlueprintActivationCommand(_)));
    if let (Some(view), Some(eye)) = (rig, layout.eye()) {
        let (stream, chunks) = RecordingStreamBuilder::new(app)
            .recording_id(id.recording_id().clone())
            .blueprint()
            .send_properties(false)
            .memory()?;
        stream.set_time_sequence("blueprint", 0);
        stream.log(
            format!("{view}/EyeControls3D"),
            &EyeControls3D::new()
                .with_kind(Eye3DKind::Orbital)
                .with_position(eye.position)
                .with_look_target(eye.look_target)
                .with_eye_up([0.0, 1.0, 0.0]),
        )?;
        msgs.extend(
            chunks
                .take()
                .into_iter()
                .filter(|m| matches!(m, LogMsg::ArrowMsg(..)) && m.store_id() == &id),
        );
    }
    rec.send_blueprint(msgs, activation);
    Ok(())
}

/// Time-series views stacked like the thesis's figures, beside the phase plane, the rig,
/// the events and the scene; with the blueprint path of the rig's 3D view.
fn blueprint(layout: &Layout) -> (Blueprint, Option<rerun::EntityPath>) {
    let plots: Vec<ContainerLike> = layout
        .views
        .iter()
        .map(|v| {
            TimeSeriesView::new(v.title)
                .with_origin("/signals")
                .with_contents(v.groups.iter().map(|g| format!("/signals/{g}/**")))
                .into()
        })
        .collect();
    let mut side: Vec<ContainerLike> = vec![];
    if layout.phase_plane.is_some() {
        side.push(
            Spatial2DView::new("Phase plane")
                .with_origin("/phase")
                .into(),
        );
    }
    let mut rig = None;
    if !layout.bodies.is_empty() {
        let view: ContainerLike = Spatial3DView::new("Rig").with_origin("/rig").into();
        if let ContainerLike::View(v) = &view {
            rig = Some(v.blueprint_path());
        }
        side.push(view);
    }
    side.push(TextLogView::new("Events").with_origin("/events").into());
    side.push(TextDocumentView::new("Scene").with_origin("/scene").into());
    let blueprint = Blueprint::new(Horizontal::new([
        Vertical::new(plots).into(),
        Vertical::new(side).into(),
    ]));
    (blueprint, rig)
}
