//! One part of a dataset table as Parquet bytes, every column with its unit.
//!
//! polars' Parquet writer takes no field metadata, so the Arrow schema it would embed
//! (`ARROW:schema`, the IPC schema readers such as PyArrow, Polars and Spark restore
//! fields from) is built here with a `unit` entry in every field's metadata, and given
//! to the writer as the file's key-value metadata (the writer then embeds it as is).
//! The units are also in the file key `loadercal:units` (JSON, column -> unit), which
//! readers that drop Arrow field metadata (DuckDB) still show. Unitless columns have
//! the unit "" (text, counts, identifiers) or "1" (a ratio).

use std::path::Path;

use anyhow::Context;
use polars::prelude::{
    ArrowSchema, Column, CompatLevel, DataFrame, KeyValueMetadata, ParquetCompression,
    ParquetWriter, PlSmallStr,
};
use polars_parquet::write::KeyValue;

/// A column's values.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<Option<f64>>),
    I64(Vec<i64>),
    Str(Vec<Option<String>>),
    Bool(Vec<Option<bool>>),
}

/// A named column with its unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Col {
    pub name: &'static str,
    pub unit: &'static str,
    pub values: Values,
}

impl Col {
    pub fn f64(name: &'static str, unit: &'static str, v: Vec<Option<f64>>) -> Col {
        // Non-finite numbers are written as nulls.
        let v = v.into_iter().map(|x| x.filter(|x| x.is_finite())).collect();
        Col {
            name,
            unit,
            values: Values::F64(v),
        }
    }
    pub fn i64(name: &'static str, v: Vec<i64>) -> Col {
        Col {
            name,
            unit: "",
            values: Values::I64(v),
        }
    }
    pub fn text(name: &'static str, v: Vec<Option<String>>) -> Col {
        Col {
            name,
            unit: "",
            values: Values::Str(v),
        }
    }
    pub fn flag(name: &'static str, v: Vec<Option<bool>>) -> Col {
        Col {
            name,
            unit: "",
            values: Values::Bool(v),
        }
    }
    fn len(&self) -> usize {
        match &self.values {
            Values::F64(v) => v.len(),
            Values::I64(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }
    fn column(&self) -> Column {
        let name: PlSmallStr = self.name.into();
        match &self.values {
            Values::F64(v) => Column::new(name, v),
            Values::I64(v) => Column::new(name, v),
            Values::Str(v) => Column::new(name, v),
            Values::Bool(v) => Column::new(name, v),
        }
    }
}

/// The Parquet bytes of a table part (Snappy), with `extra` file key-value pairs.
pub fn part_bytes(cols: &[Col], extra: &[(&str, String)]) -> anyhow::Result<Vec<u8>> {
    let n = cols.first().map_or(0, Col::len);
    let mut df = DataFrame::new(n, cols.iter().map(Col::column).collect())
        .context("cannot build a dataset table")?;
    let schema: ArrowSchema = df
        .schema()
        .iter()
        .zip(cols)
        .map(|((name, dtype), c)| {
            let mut af = dtype.to_arrow_field(name.clone(), CompatLevel::newest());
            af = af.with_metadata([("unit".into(), c.unit.into())].into_iter().collect());
            (af.name.clone(), af)
        })
        .collect();
    let units: serde_json::Map<String, serde_json::Value> = cols
        .iter()
        .map(|c| (c.name.to_string(), c.unit.into()))
        .collect();
    let mut kv = vec![
        polars_parquet::write::schema_to_metadata_key(&schema),
        KeyValue {
            key: "loadercal:units".into(),
            value: Some(serde_json::Value::Object(units).to_string()),
        },
    ];
    for (k, v) in extra {
        kv.push(KeyValue {
            key: (*k).into(),
            value: Some(v.clone()),
        });
    }
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .with_compression(ParquetCompression::Snappy)
        .with_key_value_metadata(Some(KeyValueMetadata::Static(kv)))
        .finish(&mut df)
        .context("cannot write Parquet")?;
    Ok(buf)
}

/// The file key-value metadata of a Parquet file.
pub fn key_values(path: &Path) -> anyhow::Result<Vec<(String, String)>> {
    let mut f = std::fs::File::open(path).with_context(|| path.display().to_string())?;
    let meta = polars_parquet::read::read_metadata(&mut f)
        .map_err(|e| anyhow::anyhow!("{}: not a Parquet file: {e}", path.display()))?;
    Ok(meta
        .key_value_metadata()
        .iter()
        .flatten()
        .map(|kv| (kv.key.clone(), kv.value.clone().unwrap_or_default()))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn units_are_in_the_field_metadata_and_read_back() {
        let cols = vec![
            Col::f64("payload_kg", "kg", vec![Some(1500.0), None, Some(f64::NAN)]),
            Col::i64("lift", vec![1, 2, 3]),
            Col::text("log_path", vec![Some("a".into()), None, Some("c".into())]),
        ];
        let bytes = part_bytes(&cols, &[("loadercal:log_path", "a".into())]).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("part.parquet");
        std::fs::write(&p, &bytes).unwrap();
        let kv = key_values(&p).unwrap();
        let get = |k: &str| kv.iter().find(|(a, _)| a == k).map(|(_, v)| v.clone());
        assert_eq!(get("loadercal:log_path").as_deref(), Some("a"));
        let units: serde_json::Value =
            serde_json::from_str(&get("loadercal:units").unwrap()).unwrap();
        assert_eq!(units["payload_kg"], "kg");
        // The Arrow schema polars reads back carries the unit of every field.
        let mut f = std::fs::File::open(&p).unwrap();
        let meta = polars_parquet::read::read_metadata(&mut f).unwrap();
        let schema = polars_parquet::read::infer_schema(&meta).unwrap();
        let field = schema.get("payload_kg").unwrap();
        let unit = field.metadata.as_ref().and_then(|m| m.get("unit")).cloned();
        assert_eq!(unit.as_deref(), Some("kg"));
        // The values: the NaN became a null like the blank.
        use polars::prelude::SerReader;
        let df = polars::prelude::ParquetReader::new(std::fs::File::open(&p).unwrap())
            .finish()
            .unwrap();
        let col = df.column("payload_kg").unwrap().f64().unwrap().clone();
        assert_eq!(col.get(0), Some(1500.0));
        assert_eq!(col.null_count(), 2);
    }
}
