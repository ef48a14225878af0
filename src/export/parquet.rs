//! Parquet trace files: one row group of typed, nullable columns (Float64, Boolean, Utf8),
//! uncompressed.

use std::sync::Arc;

use arrow::array::{ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray};
use arrow::datatypes::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;

use super::{Cell, Column, Kind};
use crate::sim::TraceSample;

pub(super) fn encode(columns: &[Column], samples: &[TraceSample]) -> Result<Vec<u8>, String> {
    let fields: Vec<Field> = columns
        .iter()
        .map(|c| {
            let ty = match c.kind {
                Kind::Number => DataType::Float64,
                Kind::Flag => DataType::Boolean,
                Kind::Text => DataType::Utf8,
            };
            Field::new(&c.name, ty, c.kind != Kind::Flag)
        })
        .collect();
    let arrays: Vec<ArrayRef> = columns.iter().map(|c| array(c, samples)).collect();
    let schema = Arc::new(Schema::new(fields));
    let batch = RecordBatch::try_new(schema.clone(), arrays).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut out, schema, None).map_err(|e| e.to_string())?;
    writer.write(&batch).map_err(|e| e.to_string())?;
    writer.close().map_err(|e| e.to_string())?;
    Ok(out)
}

fn array(column: &Column, samples: &[TraceSample]) -> ArrayRef {
    let cells = samples.iter().map(|s| column.cell(s));
    match column.kind {
        Kind::Number => Arc::new(Float64Array::from_iter(cells.map(|c| match c {
            Cell::Number(v) => v,
            _ => None,
        }))),
        Kind::Flag => Arc::new(BooleanArray::from_iter(
            cells.map(|c| Some(matches!(c, Cell::Flag(true)))),
        )),
        Kind::Text => Arc::new(StringArray::from_iter(cells.map(|c| match c {
            Cell::Text(t) => t,
            _ => None,
        }))),
    }
}
