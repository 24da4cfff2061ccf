//! Fixed limits on the work one command does, and the checks of numbers at the
//! door (flags, files). Every limit is checked before anything is allocated, and
//! its error names the value, the limit and the estimate. The limits are listed in
//! README.md ("Limits").
//!
//! Values on the command line are parsed by the clap value parsers below, shared
//! by every command: [`finite`] refuses NaN, inf and magnitudes past
//! [`MAX_MAGNITUDE`] (no physical input of this program comes near 1e12 in SI or
//! in the flag's unit, and 1e308 overflows the first multiplication).

use anyhow::bail;

/// Grid points per stroke of `sweep --n` (16 M poses at the limit).
pub const MAX_SWEEP_N: usize = 4000;
/// Grid points per stroke of `compare-models --n` (its surfaces hold N x N cells
/// each, drawn as PNG and SVG: 640 000 cells at the limit).
pub const MAX_COMPARE_N: usize = 800;
/// Columns of one log.
pub const MAX_COLUMNS: usize = 100_000;
/// Values (rows x columns) of one log: 2 GiB of f64.
pub const MAX_VALUES: u64 = 1 << 28;
/// Bytes of one member of an xlsx/ods zip, decompressed.
pub const MAX_ZIP_MEMBER_BYTES: u64 = 1 << 30;
/// Bytes of all the members of an xlsx/ods zip together, decompressed.
pub const MAX_ZIP_TOTAL_BYTES: u64 = 2 << 30;
/// Bytes of one shared string (`<si>` element) of an xlsx: Excel itself holds at
/// most 32 767 characters in a cell, which is at most 128 KiB of XML even with
/// every character escaped; 1 MiB leaves room.
pub const MAX_SHARED_STRING_BYTES: usize = 1 << 20;
/// The largest magnitude a number on the command line or in a machine file may have.
pub const MAX_MAGNITUDE: f64 = 1e12;

/// Refuses a grid of `n` points per stroke outside 2..=`max` (`what`: the flag or key).
pub fn grid(n: usize, max: usize, what: &str) -> anyhow::Result<()> {
    if n < 2 {
        bail!("{what} {n}: expected at least 2 grid points per stroke");
    }
    if n > max {
        let cells = (n as u128) * (n as u128);
        bail!(
            "{what} {n}: at most {max} grid points per stroke (that grid would be {cells} points; the limit is {})",
            max * max
        );
    }
    Ok(())
}

/// Refuses a table of `rows` x `cols` values past [`MAX_COLUMNS`] or [`MAX_VALUES`]
/// (`source` names the file).
pub fn table(rows: usize, cols: usize, source: &str) -> anyhow::Result<()> {
    if cols > MAX_COLUMNS {
        bail!("{source}: {cols} columns, more than the limit of {MAX_COLUMNS}");
    }
    let values = rows as u64 * cols as u64;
    if values > MAX_VALUES {
        bail!(
            "{source}: about {rows} rows x {cols} columns = {values} values ({} MiB), more than the limit of {MAX_VALUES} values",
            (values * 8) >> 20
        );
    }
    Ok(())
}

/// Refuses NaN, inf and magnitudes past [`MAX_MAGNITUDE`]; `what` names the key
/// or flag in the message.
pub fn check_finite(x: f64, what: &str) -> anyhow::Result<f64> {
    if !x.is_finite() {
        bail!("{what} = {x}: expected a finite number");
    }
    if x.abs() > MAX_MAGNITUDE {
        bail!("{what} = {x:e}: expected a magnitude of at most {MAX_MAGNITUDE:e}");
    }
    Ok(x)
}

/// The first number in a parsed TOML tree (a machine, parameter file) that is NaN,
/// inf or past [`MAX_MAGNITUDE`]: its dotted key and value.
pub fn bad_number(v: &toml::Value, key: &str) -> Option<(String, f64)> {
    let join = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match v {
        toml::Value::Float(x) if !x.is_finite() || x.abs() > MAX_MAGNITUDE => {
            Some((key.to_string(), *x))
        }
        toml::Value::Integer(i) if (*i as f64).abs() > MAX_MAGNITUDE => {
            Some((key.to_string(), *i as f64))
        }
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| bad_number(v, &join(k))),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, v)| bad_number(v, &format!("{key}[{i}]"))),
        _ => None,
    }
}

/// The first point of the tables `sections` of a parsed TOML tree (a machine's
/// `[chassis]`, `[boom]`, ...) that is an array of numbers without exactly two
/// (x, z): its dotted key and how many numbers it has. serde reads the first two
/// of `[x, z, y]` and would drop the third silently.
pub fn bad_point(v: &toml::Value, sections: &[&str]) -> Option<(String, usize)> {
    let t = v.as_table()?;
    sections.iter().find_map(|s| {
        t.get(*s)?.as_table()?.iter().find_map(|(k, v)| match v {
            toml::Value::Array(a)
                if a.len() != 2 && a.iter().all(|x| x.is_float() || x.is_integer()) =>
            {
                Some((format!("{s}.{k}"), a.len()))
            }
            _ => None,
        })
    })
}

/// clap value parser: a finite number of magnitude at most [`MAX_MAGNITUDE`].
pub fn finite(s: &str) -> Result<f64, String> {
    let x: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("\"{}\" is not a number", crate::input::one_line(s)))?;
    if !x.is_finite() {
        return Err(format!("{s}: expected a finite number"));
    }
    if x.abs() > MAX_MAGNITUDE {
        return Err(format!(
            "{s}: expected a magnitude of at most {MAX_MAGNITUDE:e}"
        ));
    }
    Ok(x)
}

/// clap value parser: a finite number >= 0.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let x = finite(s)?;
    if x < 0.0 {
        return Err(format!("{s}: expected a number >= 0"));
    }
    Ok(x)
}

/// clap value parser: a finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let x = finite(s)?;
    if x <= 0.0 {
        return Err(format!("{s}: expected a number > 0"));
    }
    Ok(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_of_three_numbers_is_found_and_other_arrays_are_not_points() {
        let tree: toml::Value = toml::from_str(
            "[chassis]\nO = [0.0, 0.0]\nA = [1, 2, 3]\n[sensors]\nc = [1.0, 2.0, 3.0]\n",
        )
        .unwrap();
        assert_eq!(
            bad_point(&tree, &["chassis", "boom"]),
            Some(("chassis.A".to_string(), 3))
        );
        assert_eq!(bad_point(&tree, &["boom", "sensors_not"]), None);
    }

    #[test]
    fn flags_refuse_nan_inf_and_overflow() {
        for bad in ["NaN", "inf", "-inf", "1e308", "x"] {
            assert!(finite(bad).is_err(), "{bad}");
        }
        assert_eq!(finite("-12.5"), Ok(-12.5));
        assert!(positive("0").is_err());
        assert!(non_negative("-1").is_err());
        assert_eq!(non_negative("0"), Ok(0.0));
    }

    #[test]
    fn a_bad_number_in_a_toml_tree_is_named_by_its_key() {
        let v: toml::Value = toml::from_str("[boom]\nmass = 1e308\n").unwrap();
        assert_eq!(bad_number(&v, ""), Some(("boom.mass".into(), 1e308)));
        let v: toml::Value = toml::from_str("[c]\nO = [0.0, nan]\n").unwrap();
        let (k, x) = bad_number(&v, "").unwrap();
        assert!(k == "c.O[1]" && x.is_nan());
        let v: toml::Value = toml::from_str("g = 9.81\n").unwrap();
        assert_eq!(bad_number(&v, ""), None);
    }

    #[test]
    fn grids_and_tables_name_the_limit_and_the_estimate() {
        let e = grid(4001, MAX_SWEEP_N, "--n").unwrap_err().to_string();
        assert!(
            e.contains("at most 4000") && e.contains("16008001 points"),
            "{e}"
        );
        let e = grid(usize::MAX, MAX_SWEEP_N, "--n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("at most 4000"), "{e}");
        assert!(grid(1, MAX_SWEEP_N, "--n").is_err());
        grid(2, MAX_SWEEP_N, "--n").unwrap();
        let e = table(1 << 20, 1 << 10, "x.csv").unwrap_err().to_string();
        assert!(e.contains("1073741824 values (8192 MiB)"), "{e}");
        assert!(table(1, MAX_COLUMNS + 1, "x.csv").is_err());
    }
}
