//! A killed run's recording rewritten into a finished file (`fours repair`): every whole
//! record up to the cut, read with the formats' own streaming readers, written again by the
//! formats' own writers, which close it (the `.rrd`'s footer, the MCAP's summary).

use crate::read::ReadError;
use crate::Cause;
use rerun::log::LogMsg;
use std::collections::BTreeMap;
use std::path::Path;

/// What a repair kept.
#[derive(Clone, Debug, PartialEq)]
pub struct Repaired {
    /// Records written: messages of an `.rrd` or an MCAP.
    pub records: u64,
    /// Why reading stopped before the end of the file (the killed run's unfinished tail), or
    /// `None` when the file read to its end.
    pub cut: Option<String>,
}

/// Rewrites the `.rrd` at `from` into `to`: every message the decoder reads before the first
/// undecodable one, then the footer.
pub fn rrd(from: &Path, to: &Path) -> Result<Repaired, ReadError> {
    let file = std::fs::File::open(from).map_err(|e| ReadError::new(from, e))?;
    let mut encoder = crate::rrd_file::encoder(to).map_err(|e| ReadError::new(to, e))?;
    let write = |e: re_log_encoding::EncodeError| ReadError::new(to, e);
    let (mut records, mut cut) = (0, None);
    for msg in re_log_encoding::DecoderApp::decode_lazy(std::io::BufReader::new(file)) {
        let msg: LogMsg = match msg {
            Ok(m) => m,
            Err(e) => {
                cut = Some(e.to_string());
                break;
            }
        };
        encoder.append(&msg).map_err(write)?;
        records += 1;
    }
    encoder.finish().map_err(write)?;
    let file = encoder.into_inner().map_err(write)?.into_file();
    file.sync_all().map_err(|e| ReadError::new(to, e))?;
    Ok(Repaired { records, cut })
}

/// Rewrites the MCAP at `from` into `to`: its schemas, channels, messages, attachments and
/// metadata up to the first record that cannot be read (inside chunks too), then the summary.
pub fn mcap(from: &Path, to: &Path) -> Result<Repaired, ReadError> {
    use mcap::records::Record;
    let bytes = std::fs::read(from).map_err(|e| ReadError::new(from, e))?;
    let write = |e: mcap::McapError| ReadError::new(to, e);
    let records = mcap::read::ChunkFlattener::new(&bytes).map_err(|e| ReadError::new(from, e))?;
    let file = std::fs::File::create(to).map_err(|e| ReadError::new(to, e))?;
    let mut out: Option<mcap::Writer<std::io::BufWriter<std::fs::File>>> = None;
    let mut file = Some(file);
    let (mut schemas, mut channels) = (BTreeMap::new(), BTreeMap::new());
    let (mut n, mut cut) = (0, None);
    for record in records {
        let record = match record {
            Ok(r) => r,
            Err(e) => {
                cut = Some(e.to_string());
                break;
            }
        };
        // The header comes first and carries the profile the new file keeps.
        if out.is_none() {
            let profile = match &record {
                Record::Header(h) => h.profile.clone(),
                _ => String::new(),
            };
            let f = std::io::BufWriter::new(file.take().expect("created above"));
            out = Some(
                mcap::WriteOptions::new()
                    .profile(profile)
                    .create(f)
                    .map_err(write)?,
            );
        }
        let w = out.as_mut().expect("opened above");
        match record {
            Record::Schema { header, data } => {
                let id = w
                    .add_schema(&header.name, &header.encoding, &data)
                    .map_err(write)?;
                schemas.insert(header.id, id);
            }
            Record::Channel(c) => {
                // Schema 0 is "none"; a channel of an unknown schema is damage: cut there.
                let Some(schema) = (c.schema_id == 0)
                    .then_some(0)
                    .or_else(|| schemas.get(&c.schema_id).copied())
                else {
                    cut = Some(format!("channel {} names an unknown schema", c.id));
                    break;
                };
                let id = w
                    .add_channel(schema, &c.topic, &c.message_encoding, &c.metadata)
                    .map_err(write)?;
                channels.insert(c.id, id);
            }
            Record::Message { mut header, data } => {
                let Some(&id) = channels.get(&header.channel_id) else {
                    cut = Some(format!(
                        "a message on unknown channel {}",
                        header.channel_id
                    ));
                    break;
                };
                header.channel_id = id;
                w.write_to_known_channel(&header, &data).map_err(write)?;
                n += 1;
            }
            Record::Attachment { header, data, .. } => w
                .attach(&mcap::Attachment {
                    log_time: header.log_time,
                    create_time: header.create_time,
                    name: header.name,
                    media_type: header.media_type,
                    data,
                })
                .map_err(write)?,
            Record::Metadata(m) => w.write_metadata(&m).map_err(write)?,
            // Indexes, statistics and the summary are written anew; the data end ends it.
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    let mut w = match out {
        Some(w) => w,
        None => {
            return Err(ReadError::new(
                from,
                Cause::from(cut.unwrap_or_else(|| "no MCAP header".into())),
            ))
        }
    };
    w.finish().map_err(write)?;
    let f = w
        .into_inner()
        .into_inner()
        .map_err(|e| ReadError::new(to, e.into_error()))?;
    f.sync_all().map_err(|e| ReadError::new(to, e))?;
    Ok(Repaired { records: n, cut })
}
