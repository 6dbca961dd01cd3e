//! A study's table: a CSV (and optionally its Parquet twin) written chunk by chunk, every
//! cell printed one way so tables compare byte for byte.

use arrow_array::{ArrayRef, Float64Array, RecordBatch, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use crate::run::partial;

/// A table that cannot be written, and why.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct TableError {
    pub path: PathBuf,
    pub message: String,
}

/// A table cell: the same value always prints the same way, so tables compare byte for byte.
pub fn cell(v: f64) -> String {
    crate::registry::number_text(v)
}

/// The CSV table and, optionally, the same rows as Parquet, written chunk by chunk into
/// `<file>.partial` and renamed when finished: a table under its own name is complete (a
/// killed study leaves its rows so far in the `.partial` file).
pub struct TableWriter {
    _lock: crate::run::OutputLock,
    path: PathBuf,
    csv: csv::Writer<File>,
    parquet: Option<(PathBuf, ArrowWriter<File>, Arc<Schema>)>,
    header: Vec<String>,
}

pub(crate) fn table_error(path: &Path, e: impl std::fmt::Display) -> TableError {
    TableError {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl TableWriter {
    /// Creates `path` (and `path` with extension `.parquet` when `parquet`).
    pub fn create(path: &Path, header: &[String], parquet: bool) -> Result<Self, TableError> {
        let dir = path.parent().unwrap_or(Path::new(""));
        let stem = path
            .file_stem()
            .map_or("table".into(), |s| s.to_string_lossy().into_owned());
        let lock = crate::run::OutputLock::acquire_all([(dir, stem.as_str())])
            .map_err(|(dir, e)| table_error(&dir, e))?
            .remove(0);
        let file = File::create(partial(path)).map_err(|e| table_error(path, e))?;
        let mut csv = csv::Writer::from_writer(file);
        if let Err(e) = csv.write_record(header).and_then(|()| Ok(csv.flush()?)) {
            // Not even the header: a table that never started leaves nothing.
            let _ = std::fs::remove_file(partial(path));
            return Err(table_error(path, e));
        }
        let parquet = if parquet {
            let p = path.with_extension("parquet");
            let fields: Vec<Field> = header
                .iter()
                .map(|h| match h.as_str() {
                    "run" | "draw" => Field::new(h, DataType::UInt64, false),
                    "variant" | "scene" | "status" => Field::new(h, DataType::Utf8, false),
                    _ => Field::new(h, DataType::Float64, false),
                })
                .collect();
            let schema = Arc::new(Schema::new(fields));
            let props = WriterProperties::builder()
                .set_compression(Compression::SNAPPY)
                // Row groups of a bounded size: the writer buffers one in memory.
                .set_max_row_group_row_count(Some(8192))
                .build();
            let w = File::create(partial(&p))
                .map_err(|e| table_error(&p, e))
                .and_then(|f| {
                    ArrowWriter::try_new(f, schema.clone(), Some(props))
                        .map_err(|e| table_error(&p, e))
                })
                .inspect_err(|_| {
                    let _ = std::fs::remove_file(partial(path));
                    let _ = std::fs::remove_file(partial(&p));
                })?;
            Some((p, w, schema))
        } else {
            None
        };
        Ok(TableWriter {
            _lock: lock,
            path: path.to_path_buf(),
            csv,
            parquet,
            header: header.to_vec(),
        })
    }

    /// Appends records (every cell as text, in header order) and flushes the CSV.
    pub fn write(&mut self, records: &[Vec<String>]) -> Result<(), TableError> {
        for r in records {
            self.csv
                .write_record(r)
                .map_err(|e| table_error(&self.path, e))?;
        }
        self.csv.flush().map_err(|e| table_error(&self.path, e))?;
        if let Some((p, w, schema)) = &mut self.parquet {
            if records.is_empty() {
                return Ok(());
            }
            let columns: Vec<ArrayRef> = self
                .header
                .iter()
                .enumerate()
                .map(|(c, h)| -> ArrayRef {
                    let col = records.iter().map(|r| r[c].as_str());
                    match h.as_str() {
                        "run" | "draw" => Arc::new(UInt64Array::from_iter_values(
                            col.map(|s| s.parse::<u64>().unwrap_or(u64::MAX)),
                        )),
                        "variant" | "scene" | "status" => {
                            Arc::new(StringArray::from_iter_values(col))
                        }
                        _ => Arc::new(Float64Array::from_iter_values(
                            col.map(|s| s.parse::<f64>().unwrap_or(f64::NAN)),
                        )),
                    }
                })
                .collect();
            let batch =
                RecordBatch::try_new(schema.clone(), columns).map_err(|e| table_error(p, e))?;
            w.write(&batch).map_err(|e| table_error(p, e))?;
        }
        Ok(())
    }

    /// Closes both files; the Parquet file gets its footer (it is unreadable without one).
    pub fn finish(self) -> Result<Vec<PathBuf>, TableError> {
        let mut csv = self.csv;
        csv.flush().map_err(|e| table_error(&self.path, e))?;
        drop(csv);
        let mut written = vec![self.path.clone()];
        if let Some((p, w, _)) = self.parquet {
            w.close().map_err(|e| table_error(&p, e))?;
            written.push(p);
        }
        for p in &written {
            std::fs::rename(partial(p), p).map_err(|e| table_error(p, e))?;
        }
        Ok(written)
    }

    /// Removes what was written: a table that must not exist half (a failed merge).
    pub fn abandon(self) {
        let _ = std::fs::remove_file(partial(&self.path));
        if let Some((p, _, _)) = &self.parquet {
            let _ = std::fs::remove_file(partial(p));
        }
    }
}
