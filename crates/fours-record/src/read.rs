//! Reading recordings back, for tests and for `fours plot`.

use crate::Cause;
use rerun::log::{Chunk, LogMsg};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A recording that cannot be read, with the error underneath.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct ReadError {
    pub path: PathBuf,
    pub source: Cause,
}

impl ReadError {
    pub(crate) fn new(path: &Path, e: impl Into<Cause>) -> Self {
        ReadError {
            path: path.to_path_buf(),
            source: e.into(),
        }
    }
}

/// Calls `f` on every message of an MCAP file, in file order; a message that cannot be read
/// (a killed run's unfinished chunk) is an error.
fn for_each_message(
    path: &Path,
    mut f: impl FnMut(&mcap::Message) -> Result<(), Cause>,
) -> Result<(), ReadError> {
    let err = |e: Cause| ReadError::new(path, e);
    let bytes = std::fs::read(path).map_err(|e| err(e.into()))?;
    for m in mcap::MessageStream::new(&bytes).map_err(|e| err(e.into()))? {
        f(&m.map_err(|e| err(e.into()))?).map_err(err)?;
    }
    Ok(())
}

/// Calls `f` on every chunk of an `.rrd` file (with whether it belongs to the blueprint),
/// decoded with Rerun's own decoder. Reading stops at the first undecodable message (a killed
/// run's unflushed tail); that error is returned.
fn for_each_chunk(path: &Path, mut f: impl FnMut(bool, &Chunk)) -> Option<ReadError> {
    let file = match std::fs::File::open(path) {
        Ok(file) => file,
        Err(e) => return Some(ReadError::new(path, e)),
    };
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => return Some(ReadError::new(path, e)),
        };
        let LogMsg::ArrowMsg(store, arrow) = msg else {
            continue;
        };
        match Chunk::from_arrow_msg(&arrow) {
            Ok(chunk) => f(store.is_blueprint(), &chunk),
            Err(e) => return Some(ReadError::new(path, e)),
        }
    }
    None
}

/// Whether a recording chunk is of `entity` (given with or without the leading slash).
fn is_entity(blueprint: bool, chunk: &Chunk, entity: &str) -> bool {
    !blueprint
        && chunk.entity_path().to_string().trim_start_matches('/') == entity.trim_start_matches('/')
}

/// One `/signals/<group>` message: the group's name, the log time [ns] and the JSON object.
pub type SignalMessage = (String, u64, serde_json::Map<String, serde_json::Value>);

/// Every message of every `/signals/<group>` channel of an MCAP file, in file order: the
/// group's name, the log time [ns] and the decoded JSON object; with the first reading error
/// if there was one (what came before it is kept, as of a killed run).
pub fn mcap_signals(path: &Path) -> (Vec<SignalMessage>, Option<ReadError>) {
    let mut out = vec![];
    let err = for_each_message(path, |m| {
        if let Some(group) = m.channel.topic.strip_prefix("/signals/") {
            if let serde_json::Value::Object(o) = serde_json::from_slice(&m.data)? {
                out.push((group.to_string(), m.log_time, o));
            }
        }
        Ok(())
    })
    .err();
    (out, err)
}

/// Message counts per topic of an MCAP file.
pub fn mcap_topics(path: &Path) -> Result<BTreeMap<String, usize>, ReadError> {
    let mut out = BTreeMap::new();
    for_each_message(path, |m| {
        *out.entry(m.channel.topic.clone()).or_insert(0) += 1;
        Ok(())
    })?;
    Ok(out)
}

/// The bodies drawn by the `/scene` channel of an MCAP file: entity id and the number of
/// triangles of its mesh (0 for a box).
pub fn mcap_scene_bodies(path: &Path) -> Result<Vec<(String, usize)>, ReadError> {
    use foxglove::Decode;
    let mut out = vec![];
    for_each_message(path, |m| {
        if m.channel.topic == "/scene" {
            let update = foxglove::schemas::SceneUpdate::decode(&m.data[..])?;
            for e in update.entities {
                out.push((
                    e.id.clone(),
                    e.triangles.iter().map(|t| t.points.len() / 3).sum(),
                ));
            }
        }
        Ok(())
    })?;
    Ok(out)
}

/// The texts of the `/events` log entries of an MCAP file, in order.
pub fn mcap_events(path: &Path) -> Result<Vec<String>, ReadError> {
    use foxglove::Decode;
    let mut out = vec![];
    for_each_message(path, |m| {
        if m.channel.topic == "/events" {
            out.push(foxglove::schemas::Log::decode(&m.data[..])?.message);
        }
        Ok(())
    })?;
    Ok(out)
}

/// The scalar samples of one entity of an `.rrd` file as (sample index, value), with the first
/// decoding error if there was one (what came before it is kept).
pub fn rrd_scalars(path: &Path, entity: &str) -> (Vec<(i64, f64)>, Option<ReadError>) {
    let component = rerun::Scalars::descriptor_scalars().component;
    let sample = rerun::time::TimelineName::from_static_str(crate::rerun_out::SAMPLE);
    let mut out = vec![];
    let err = for_each_chunk(path, |blueprint, chunk| {
        let Some(times) = chunk
            .timelines()
            .get(&sample)
            .filter(|_| is_entity(blueprint, chunk, entity))
        else {
            return;
        };
        for (n, v) in times
            .times_raw()
            .iter()
            .zip(chunk.iter_slices::<f64>(component))
        {
            if let Some(v) = v.first() {
                out.push((*n, *v));
            }
        }
    });
    (out, err)
}

/// (sample index, simulation time [s]) of every row of the `signals/displacement/x1` entity of
/// an `.rrd` file, with the first decoding error if there was one.
pub fn rrd_times(path: &Path) -> (Vec<(i64, f64)>, Option<ReadError>) {
    let sample = rerun::time::TimelineName::from_static_str(crate::rerun_out::SAMPLE);
    let sim = rerun::time::TimelineName::from_static_str(crate::rerun_out::SIM_TIME);
    let mut out = vec![];
    let err = for_each_chunk(path, |blueprint, chunk| {
        if !is_entity(blueprint, chunk, "signals/displacement/x1") {
            return;
        }
        if let (Some(n), Some(t)) = (chunk.timelines().get(&sample), chunk.timelines().get(&sim)) {
            out.extend(
                n.times_raw()
                    .iter()
                    .zip(t.times_raw())
                    .map(|(n, ns)| (*n, *ns as f64 * 1e-9)),
            );
        }
    });
    (out, err)
}

/// The views of the blueprint of an `.rrd` file (its `view/<id>` entities, one per view of
/// the layout).
pub fn rrd_blueprint_views(path: &Path) -> Result<Vec<String>, ReadError> {
    let mut views = BTreeSet::new();
    let err = for_each_chunk(path, |blueprint, chunk| {
        let entity = chunk.entity_path().to_string();
        let parts: Vec<&str> = entity.trim_start_matches('/').split('/').collect();
        if blueprint && parts.len() == 2 && parts[0] == "view" {
            views.insert(entity);
        }
    });
    err.map_or(Ok(views.into_iter().collect()), Err)
}

/// The 3D views' cameras in the blueprint of an `.rrd` file: each `view/<id>/EyeControls3D`
/// entity with its eye position and look target [m].
pub fn rrd_blueprint_eyes(path: &Path) -> Result<Vec<(String, crate::Eye)>, ReadError> {
    use rerun::external::re_sdk_types::blueprint::archetypes::EyeControls3D;
    let first = |chunk: &Chunk, d: rerun::ComponentDescriptor| {
        chunk
            .iter_component::<rerun::components::Position3D>(d.component)
            .flat_map(|v| v.to_vec())
            .next()
            .map(|p| [p.x(), p.y(), p.z()])
    };
    let mut eyes = vec![];
    let err = for_each_chunk(path, |blueprint, chunk| {
        let entity = chunk.entity_path().to_string();
        if blueprint && entity.ends_with("/EyeControls3D") {
            let position = first(chunk, EyeControls3D::descriptor_position());
            let look_target = first(chunk, EyeControls3D::descriptor_look_target());
            if let (Some(position), Some(look_target)) = (position, look_target) {
                eyes.push((
                    entity,
                    crate::Eye {
                        position,
                        look_target,
                    },
                ));
            }
        }
    });
    err.map_or(Ok(eyes), Err)
}

/// The entity paths of the recording (not the blueprint) of an `.rrd` file.
pub fn rrd_entities(path: &Path) -> Result<BTreeSet<String>, ReadError> {
    let mut out = BTreeSet::new();
    let err = for_each_chunk(path, |blueprint, chunk| {
        if !blueprint {
            out.insert(chunk.entity_path().to_string());
        }
    });
    err.map_or(Ok(out), Err)
}

/// Whether an `.rrd` file ends with Rerun's stream footer, where `rerun rrd verify` finds its
/// manifests (a killed run's file does not).
pub fn rrd_is_finished(path: &Path) -> Result<bool, ReadError> {
    use re_log_encoding::{Decodable, StreamFooter};
    use std::io::{Read, Seek, SeekFrom};
    let mut file = std::fs::File::open(path).map_err(|e| ReadError::new(path, e))?;
    let n = StreamFooter::ENCODED_SIZE_BYTES as u64;
    if file.metadata().map_err(|e| ReadError::new(path, e))?.len() < n {
        return Ok(false);
    }
    let mut tail = vec![0; n as usize];
    file.seek(SeekFrom::End(-(n as i64)))
        .and_then(|_| file.read_exact(&mut tail))
        .map_err(|e| ReadError::new(path, e))?;
    Ok(StreamFooter::from_rrd_bytes(&tail).is_ok())
}

/// The message count of an MCAP file's summary, or `None` when it has none (a killed run's).
pub fn mcap_summary_messages(path: &Path) -> Result<Option<u64>, ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError::new(path, e))?;
    let summary = mcap::Summary::read(&bytes).ok().flatten();
    Ok(summary.and_then(|s| s.stats).map(|s| s.message_count))
}

/// The messages of an MCAP file that its streaming reader gets to, and whether it stopped
/// at an unreadable record (a killed run's unfinished chunk) before the end.
pub fn mcap_readable_messages(path: &Path) -> Result<(u64, bool), ReadError> {
    let bytes = std::fs::read(path).map_err(|e| ReadError::new(path, e))?;
    let mut n = 0;
    for m in mcap::MessageStream::new(&bytes).map_err(|e| ReadError::new(path, e))? {
        if m.is_err() {
            return Ok((n, true));
        }
        n += 1;
    }
    Ok((n, false))
}

/// The application id of an `.rrd` file's recording (the viewer groups recordings by it).
pub fn rrd_application(path: &Path) -> Result<String, ReadError> {
    let file = std::fs::File::open(path).map_err(|e| ReadError::new(path, e))?;
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        if let LogMsg::SetStoreInfo(s) = msg.map_err(|e| ReadError::new(path, e))? {
            if !s.info.store_id.is_blueprint() {
                return Ok(s.info.store_id.application_id().to_string());
            }
        }
    }
    Err(ReadError::new(path, "no recording's store info"))
}
