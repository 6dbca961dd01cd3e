//! The MCAP recorder, through the Foxglove SDK with an explicit context: one JSON channel per
//! signal group (`/signals/<group>`), `foxglove.FrameTransform` (`/tf`) and
//! `foxglove.SceneUpdate` (`/scene`) for the bodies, `foxglove.Log` (`/events`) for events,
//! the scene as an attachment and the run's origin as metadata. Log time is simulation time.

use crate::{Event, Frame, Layout, Level, RecordError, Recorder, RunInfo, Series, FLUSH_EVERY};
use foxglove::schemas::{
    line_primitive, log, Color, CubePrimitive, FrameTransform, LinePrimitive, Log, Point3, Pose,
    Quaternion, SceneEntity, SceneUpdate, Timestamp, TriangleListPrimitive, Vector3,
};
use foxglove::{
    Channel, Context, McapAttachment, McapWriterHandle, PartialMetadata, RawChannel, Schema,
};
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::Arc;

const CHUNK_BYTES: u64 = 256 * 1024;

/// The parent frame of every body.
pub const WORLD: &str = "world";

/// A signal group's members: each one's index in the frame's values and its name.
type Members = Vec<(usize, &'static str)>;

pub struct McapRecorder {
    path: PathBuf,
    // Channels before the writer: they must outlive no sink, but the writer closes the file.
    groups: Vec<(Arc<RawChannel>, Members)>,
    tf: Channel<FrameTransform>,
    scene: Channel<SceneUpdate>,
    events: Channel<Log>,
    layout: Layout,
    frames_since_flush: usize,
    writer: McapWriterHandle<BufWriter<File>>,
    _ctx: Arc<Context>,
}

/// Nanoseconds of simulation time, the MCAP log time.
fn nanos(t: f64) -> u64 {
    (t.max(0.0) * 1e9).round() as u64
}

fn stamp(t: f64) -> Timestamp {
    let ns = nanos(t);
    Timestamp::new((ns / 1_000_000_000) as u32, (ns % 1_000_000_000) as u32)
}

impl McapRecorder {
    pub fn create(path: &Path, info: &RunInfo, layout: &Layout) -> Result<Self, RecordError> {
        let ctx = Context::new();
        let file = File::create(path).map_err(|e| RecordError::open(path, e))?;
        // Chunks of 256 KiB (uncompressed) close often, so a killed run loses little.
        let options = foxglove::McapWriteOptions::default().chunk_size(Some(CHUNK_BYTES));
        let writer = ctx
            .mcap_writer_with_options(options)
            .create(BufWriter::new(file))
            .map_err(|e| RecordError::open(path, e))?;
        let w = |e: foxglove::FoxgloveError| RecordError::write(path, e);
        let mut metadata = BTreeMap::new();
        metadata.insert("scene".into(), info.scene_name.clone());
        metadata.insert("description".into(), info.description.clone());
        metadata.insert("program".into(), info.program.clone());
        metadata.insert("git_revision".into(), info.git_revision.clone());
        writer.write_metadata("fours", metadata).map_err(w)?;
        writer
            .attach(&McapAttachment {
                log_time: 0,
                create_time: 0,
                name: format!("{}.toml", info.scene_name),
                media_type: "application/toml".into(),
                data: Cow::Owned(info.scene_toml.clone().into_bytes()),
            })
            .map_err(w)?;
        let mut groups: Vec<(&'static str, Members)> = vec![];
        for (i, s) in layout.signals.iter().enumerate() {
            match groups.iter_mut().find(|g| g.0 == s.group) {
                Some(g) => g.1.push((i, s.name)),
                None => groups.push((s.group, vec![(i, s.name)])),
            }
        }
        let groups = groups
            .into_iter()
            .map(|(group, members)| {
                let schema = json_schema(group, &members, layout);
                let ch = ctx
                    .channel_builder(format!("/signals/{group}"))
                    .message_encoding("json")
                    .schema(Schema::new(
                        format!("fours.{group}"),
                        "jsonschema",
                        schema.into_bytes(),
                    ))
                    .build_raw()
                    .map_err(w)?;
                Ok((ch, members))
            })
            .collect::<Result<Vec<_>, RecordError>>()?;
        let tf = ctx.channel_builder("/tf").build::<FrameTransform>();
        let events = ctx.channel_builder("/events").build::<Log>();
        let scene = ctx.channel_builder("/scene").build::<SceneUpdate>();
        let entities = layout
            .bodies
            .iter()
            .map(|b| SceneEntity {
                timestamp: Some(stamp(0.0)),
                frame_id: b.name.into(),
                id: b.name.into(),
                frame_locked: true,
                cubes: match b.mesh {
                    Some(_) => vec![],
                    None => vec![CubePrimitive {
                        pose: Some(identity()),
                        size: Some(Vector3 {
                            x: 2.0 * b.half_size[0] as f64,
                            y: 2.0 * b.half_size[1] as f64,
                            z: 2.0 * b.half_size[2] as f64,
                        }),
                        color: Some(color(b.color)),
                    }],
                },
                triangles: b
                    .mesh
                    .iter()
                    .map(|m| TriangleListPrimitive {
                        pose: Some(identity()),
                        points: m
                            .triangles
                            .iter()
                            .flatten()
                            .map(|&i| {
                                let [x, y, z] = m.vertices[i as usize].map(f64::from);
                                Point3 { x, y, z }
                            })
                            .collect(),
                        color: Some(color(b.color)),
                        colors: vec![],
                        indices: vec![],
                    })
                    .collect(),
                ..Default::default()
            })
            .collect();
        scene.log_with_time(
            &SceneUpdate {
                deletions: vec![],
                entities,
            },
            0u64,
        );
        Ok(McapRecorder {
            path: path.to_path_buf(),
            groups,
            tf,
            scene,
            events,
            layout: layout.clone(),
            frames_since_flush: 0,
            writer,
            _ctx: ctx,
        })
    }

    fn close(self) -> Result<PathBuf, RecordError> {
        self.writer
            .close()
            .map_err(|e| RecordError::write(&self.path, e))?;
        Ok(self.path)
    }
}

impl Recorder for McapRecorder {
    fn frame(&mut self, f: &Frame) -> Result<(), RecordError> {
        let meta = PartialMetadata {
            log_time: Some(nanos(f.t)),
        };
        for (ch, members) in &self.groups {
            let mut msg = serde_json::Map::new();
            msg.insert("t".into(), f.t.into());
            msg.insert("n".into(), f.n.into());
            for (i, name) in members {
                msg.insert((*name).into(), json_number(f.values[*i]));
            }
            let bytes = serde_json::to_vec(&msg).map_err(|e| RecordError::write(&self.path, e))?;
            ch.log_with_meta(&bytes, meta);
        }
        for (b, p) in self.layout.bodies.iter().zip(f.bodies) {
            let [tx, ty, tz] = p.translation;
            let [qx, qy, qz, qw] = p.quaternion();
            self.tf.log_with_time(
                &FrameTransform {
                    timestamp: Some(stamp(f.t)),
                    parent_frame_id: WORLD.into(),
                    child_frame_id: b.name.into(),
                    translation: Some(Vector3 {
                        x: tx,
                        y: ty,
                        z: tz,
                    }),
                    rotation: Some(Quaternion {
                        x: qx,
                        y: qy,
                        z: qz,
                        w: qw,
                    }),
                },
                nanos(f.t),
            );
        }
        if !self.layout.springs.is_empty() {
            let points = |sp: &crate::Spring| {
                sp.ends(f.bodies)
                    .iter()
                    .map(|&[x, y, z]| Point3 { x, y, z })
                    .collect::<Vec<_>>()
            };
            let lines = self
                .layout
                .springs
                .iter()
                .map(|sp| LinePrimitive {
                    r#type: line_primitive::Type::LineStrip as i32,
                    pose: Some(identity()),
                    thickness: 0.02,
                    scale_invariant: false,
                    points: points(sp),
                    color: Some(color(sp.color)),
                    colors: vec![],
                    indices: vec![],
                })
                .collect();
            let springs = SceneEntity {
                timestamp: Some(stamp(f.t)),
                frame_id: WORLD.into(),
                id: "springs".into(),
                lines,
                ..Default::default()
            };
            self.scene.log_with_time(
                &SceneUpdate {
                    deletions: vec![],
                    entities: vec![springs],
                },
                nanos(f.t),
            );
        }
        self.frames_since_flush += 1;
        if self.frames_since_flush >= FLUSH_EVERY {
            self.frames_since_flush = 0;
            self.writer
                .flush()
                .map_err(|e| RecordError::write(&self.path, e))?;
        }
        Ok(())
    }

    fn event(&mut self, e: &Event) -> Result<(), RecordError> {
        let level = match e.level {
            Level::Info => log::Level::Info,
            Level::Warning => log::Level::Warning,
            Level::Error => log::Level::Error,
        };
        self.events.log_with_time(
            &Log {
                timestamp: Some(stamp(e.t)),
                level: level as i32,
                message: e.text.clone(),
                name: "fours".into(),
                file: String::new(),
                line: 0,
            },
            nanos(e.t),
        );
        Ok(())
    }

    /// A JSON channel `/measured/<group>` with `t` and the signal, at its own stamps.
    fn series(&mut self, s: &Series) -> Result<(), RecordError> {
        let w = |e: foxglove::FoxgloveError| RecordError::write(&self.path, e);
        let schema = serde_json::json!({
            "title": format!("fours.measured.{}", s.group),
            "type": "object",
            "properties": {
                "t": {"type": "number", "description": "time on the run's clock [s]"},
                s.name: {"type": ["number", "null"], "description": format!("measured [{}]", s.unit)},
            }
        })
        .to_string();
        let ch = self
            ._ctx
            .channel_builder(format!("/measured/{}/{}", s.group, s.name))
            .message_encoding("json")
            .schema(Schema::new(
                format!("fours.measured.{}", s.group),
                "jsonschema",
                schema.into_bytes(),
            ))
            .build_raw()
            .map_err(w)?;
        for (t, v) in s.t.iter().zip(s.values) {
            let mut msg = serde_json::Map::new();
            msg.insert("t".into(), (*t).into());
            msg.insert(s.name.into(), json_number(*v));
            let bytes = serde_json::to_vec(&msg).map_err(|e| RecordError::write(&self.path, e))?;
            ch.log_with_meta(
                &bytes,
                PartialMetadata {
                    log_time: Some(nanos(*t)),
                },
            );
        }
        Ok(())
    }

    fn finish(self: Box<Self>) -> Result<PathBuf, RecordError> {
        self.close()
    }
}

fn identity() -> Pose {
    Pose {
        position: Some(Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    }
}

fn color(c: [u8; 3]) -> Color {
    Color {
        r: c[0] as f64 / 255.0,
        g: c[1] as f64 / 255.0,
        b: c[2] as f64 / 255.0,
        a: 1.0,
    }
}

/// JSON has no NaN or infinity: those are written as null.
fn json_number(v: f64) -> serde_json::Value {
    serde_json::Number::from_f64(v).map_or(serde_json::Value::Null, serde_json::Value::Number)
}

fn json_schema(group: &str, members: &[(usize, &'static str)], layout: &Layout) -> String {
    let mut props = serde_json::Map::new();
    props.insert(
        "t".into(),
        serde_json::json!({"type": "number", "description": "simulation time [s]"}),
    );
    props.insert(
        "n".into(),
        serde_json::json!({"type": "integer", "description": "sample index"}),
    );
    for (i, name) in members {
        let unit = layout.signals[*i].unit;
        props.insert(
            (*name).into(),
            serde_json::json!({"type": ["number", "null"], "description": format!("[{unit}]")}),
        );
    }
    serde_json::json!({"title": format!("fours.{group}"), "type": "object", "properties": props})
        .to_string()
}
