//! Reading recordings back, for tests and for `fours plot`.

use std::collections::BTreeMap;
use std::path::Path;

/// Every message of every `/signals/<group>` channel of an MCAP file, in file order: the
/// group's name, the log time [ns] and the decoded JSON object.
pub fn mcap_signals(
    path: &Path,
) -> Result<Vec<(String, u64, serde_json::Map<String, serde_json::Value>)>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = vec![];
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("{}: {e}", path.display()))? {
        let m = m.map_err(|e| format!("{}: {e}", path.display()))?;
        if let Some(group) = m.channel.topic.strip_prefix("/signals/") {
            let v: serde_json::Value =
                serde_json::from_slice(&m.data).map_err(|e| format!("{}: {e}", path.display()))?;
            if let serde_json::Value::Object(o) = v {
                out.push((group.to_string(), m.log_time, o));
            }
        }
    }
    Ok(out)
}

/// Message counts per topic of an MCAP file.
pub fn mcap_topics(path: &Path) -> Result<BTreeMap<String, usize>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("{}: {e}", path.display()))? {
        let m = m.map_err(|e| format!("{}: {e}", path.display()))?;
        *out.entry(m.channel.topic.clone()).or_insert(0) += 1;
    }
    Ok(out)
}

/// The scalar samples of one entity of an `.rrd` file as (sample index, value), decoded with
/// Rerun's own decoder. Reading stops at the first undecodable message (a killed run's
/// unflushed tail) and returns what came before, with the error if there was one.
pub fn rrd_scalars(path: &Path, entity: &str) -> (Vec<(i64, f64)>, Option<String>) {
    use rerun::log::{Chunk, LogMsg};
    let mut out = vec![];
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) => return (out, Some(format!("{}: {e}", path.display()))),
    };
    let component = rerun::Scalars::descriptor_scalars().component;
    let sample = rerun::time::TimelineName::from_static_str(crate::rerun_out::SAMPLE);
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => return (out, Some(e.to_string())),
        };
        let LogMsg::ArrowMsg(_, arrow) = msg else {
            continue;
        };
        let chunk = match Chunk::from_arrow_msg(&arrow) {
            Ok(c) => c,
            Err(e) => return (out, Some(e.to_string())),
        };
        if chunk.entity_path().to_string().trim_start_matches('/') != entity.trim_start_matches('/')
        {
            continue;
        }
        let Some(times) = chunk.timelines().get(&sample) else {
            continue;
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
    }
    (out, None)
}

/// The bodies drawn by the `/scene` channel of an MCAP file: entity id and the number of
/// triangles of its mesh (0 for a box).
pub fn mcap_scene_bodies(path: &Path) -> Result<Vec<(String, usize)>, String> {
    use foxglove::Decode;
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = vec![];
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("{}: {e}", path.display()))? {
        let m = m.map_err(|e| format!("{}: {e}", path.display()))?;
        if m.channel.topic == "/scene" {
            let update = foxglove::schemas::SceneUpdate::decode(&m.data[..])
                .map_err(|e| format!("{}: {e}", path.display()))?;
            for e in update.entities {
                out.push((
                    e.id.clone(),
                    e.triangles.iter().map(|t| t.points.len() / 3).sum(),
                ));
            }
        }
    }
    Ok(out)
}

/// The texts of the `/events` log entries of an MCAP file, in order.
pub fn mcap_events(path: &Path) -> Result<Vec<String>, String> {
    use foxglove::Decode;
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = vec![];
    for m in mcap::MessageStream::new(&bytes).map_err(|e| format!("{}: {e}", path.display()))? {
        let m = m.map_err(|e| format!("{}: {e}", path.display()))?;
        if m.channel.topic == "/events" {
            let log = foxglove::schemas::Log::decode(&m.data[..])
                .map_err(|e| format!("{}: {e}", path.display()))?;
            out.push(log.message);
        }
    }
    Ok(out)
}

/// (sample index, simulation time [s]) of every row of the `signals/displacement/x1` entity of
/// an `.rrd` file, with the first decoding error if there was one.
pub fn rrd_times(path: &Path) -> (Vec<(i64, f64)>, Option<String>) {
    use rerun::log::{Chunk, LogMsg};
    let mut out = vec![];
    let file = match std::fs::File::open(path) {
        Ok(f) => f,
        Err(e) => return (out, Some(format!("{}: {e}", path.display()))),
    };
    let sample = rerun::time::TimelineName::from_static_str(crate::rerun_out::SAMPLE);
    let sim = rerun::time::TimelineName::from_static_str(crate::rerun_out::SIM_TIME);
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = match msg {
            Ok(m) => m,
            Err(e) => return (out, Some(e.to_string())),
        };
        let LogMsg::ArrowMsg(_, arrow) = msg else {
            continue;
        };
        let Ok(chunk) = Chunk::from_arrow_msg(&arrow) else {
            continue;
        };
        if chunk.entity_path().to_string().trim_start_matches('/') != "signals/displacement/x1" {
            continue;
        }
        let (Some(n), Some(t)) = (chunk.timelines().get(&sample), chunk.timelines().get(&sim))
        else {
            continue;
        };
        out.extend(
            n.times_raw()
                .iter()
                .zip(t.times_raw())
                .map(|(n, ns)| (*n, *ns as f64 * 1e-9)),
        );
    }
    (out, None)
}

/// The views of the blueprint of an `.rrd` file (its `view/<id>` entities, one per view of
/// the layout), decoded with Rerun's own decoder.
pub fn rrd_blueprint_views(path: &Path) -> Result<Vec<String>, String> {
    use rerun::log::{Chunk, LogMsg};
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut views = std::collections::BTreeSet::new();
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg = msg.map_err(|e| e.to_string())?;
        let LogMsg::ArrowMsg(store, arrow) = msg else {
            continue;
        };
        if !store.is_blueprint() {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow).map_err(|e| e.to_string())?;
        let entity = chunk.entity_path().to_string();
        let parts: Vec<&str> = entity.trim_start_matches('/').split('/').collect();
        if parts.len() == 2 && parts[0] == "view" {
            views.insert(entity);
        }
    }
    Ok(views.into_iter().collect())
}

/// The entity paths of the recording (not the blueprint) of an `.rrd` file.
pub fn rrd_entities(path: &Path) -> Result<std::collections::BTreeSet<String>, String> {
    use rerun::log::{Chunk, LogMsg};
    let file = std::fs::File::open(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = std::collections::BTreeSet::new();
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let LogMsg::ArrowMsg(store, arrow) = msg.map_err(|e| e.to_string())? else {
            continue;
        };
        if !store.is_blueprint() {
            out.insert(
                Chunk::from_arrow_msg(&arrow)
                    .map_err(|e| e.to_string())?
                    .entity_path()
                    .to_string(),
            );
        }
    }
    Ok(out)
}
