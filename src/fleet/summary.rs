//! `loadercal fleet DATASET`: summaries of a batch dataset with polars' lazy engine
//! (`scan_parquet` over the Hive partitions; the `machine_id`/`date` filters are
//! pushed down to the partition folders, so a filtered query opens only their parts).
//!
//! - tonnes moved and lifts per machine per day (`lifts`), logs and failed logs
//!   (`logs`);
//! - payload error against the truck scale: each `scale_tickets` row is matched to the
//!   machine's last truck that ended at most `ticket_window_s` before it; error =
//!   weighed - scale (kg and % of the scale's net mass);
//! - empty-bucket drift per machine: the logs' empty level (`empty_level_kg`, the
//!   empty bucket's reading between cycles) against time, a least-squares line; its
//!   change over the span with the standard error from the scatter about the line; a
//!   recalibration warning when |change| exceeds the two-sided 95 % Student-t bound
//!   (t(0.975, n - 2) standard errors; at least 3 logs);
//!   lifts below `empty_kg` are counted beside it;
//! - outlier lifts: a payload below -3 u (a bucket cannot carry less than nothing) or
//!   a u above 3x the machine's median u.
//!
//! Units: kg, t (tonnes moved), s; days are the partitions' dates (the loggers' clock).

use std::collections::BTreeMap;
use std::path::Path;

use polars::prelude::*;
use serde::Serialize;

/// Which partitions to read.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Filter {
    pub machine: Option<String>,
    /// Dates (YYYY-MM-DD) from and to, inclusive.
    pub from: Option<String>,
    pub to: Option<String>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    pub empty_kg: f64,
    pub ticket_window_s: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Day {
    pub machine_id: String,
    pub date: String,
    pub lifts: u64,
    pub tonnes: f64,
    pub logs: u64,
    pub failed_logs: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Drift {
    pub machine_id: String,
    pub logs: usize,
    pub first_date: String,
    pub last_date: String,
    pub mean_empty_kg: f64,
    pub slope_kg_per_day: Option<f64>,
    /// The fitted line's change from the first to the last log (kg) and its standard error.
    pub change_kg: Option<f64>,
    pub change_u_kg: Option<f64>,
    pub empty_lifts: u64,
    pub warning: Option<String>,
    /// Each log's (start, days since 1970-01-01; empty level, kg), for the figure.
    #[serde(skip)]
    pub points: Vec<(f64, f64)>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TicketCheck {
    pub machine_id: String,
    pub time: String,
    pub ticket_truck: String,
    pub net_kg: f64,
    /// The matched truck (its log and number), None when none ended in the window.
    pub log_path: Option<String>,
    pub truck: Option<i64>,
    pub weighed_kg: Option<f64>,
    pub weighed_u_kg: Option<f64>,
    pub error_kg: Option<f64>,
    pub error_pct: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outlier {
    pub machine_id: String,
    pub log_path: String,
    pub lift: i64,
    pub payload_kg: f64,
    pub payload_u_kg: f64,
    pub why: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub dataset: String,
    pub lifts: u64,
    pub tonnes: f64,
    pub logs: u64,
    pub failed_logs: u64,
    pub days: Vec<Day>,
    pub drift: Vec<Drift>,
    pub tickets: Vec<TicketCheck>,
    /// Mean and standard deviation of the matched tickets' error_pct.
    pub ticket_error_mean_pct: Option<f64>,
    pub ticket_error_sd_pct: Option<f64>,
    pub outliers: Vec<Outlier>,
}

/// The lazy scan of `table` with the filter's predicates on the partition columns.
fn scan(dataset: &Path, table: &str, f: &Filter) -> anyhow::Result<Option<LazyFrame>> {
    let root = dataset.join(table);
    if !root.is_dir() {
        return Ok(None);
    }
    let hive: Schema = [
        Field::new("machine_id".into(), DataType::String),
        Field::new("date".into(), DataType::String),
    ]
    .into_iter()
    .collect();
    let args = ScanArgsParquet {
        hive_options: HiveOptions {
            enabled: Some(true),
            hive_start_idx: 0,
            schema: Some(Arc::new(hive)),
            try_parse_dates: false,
        },
        ..Default::default()
    };
    let glob = format!("{}/**/*.parquet", root.display());
    let mut lf = LazyFrame::scan_parquet(PlRefPath::new(glob.as_str()), args)
        .map_err(|e| anyhow::anyhow!("{}: cannot scan the table: {e}", root.display()))?;
    if let Some(m) = &f.machine {
        lf = lf.filter(col("machine_id").eq(lit(m.as_str())));
    }
    if let Some(d) = &f.from {
        lf = lf.filter(col("date").gt_eq(lit(d.as_str())));
    }
    if let Some(d) = &f.to {
        lf = lf.filter(col("date").lt_eq(lit(d.as_str())));
    }
    Ok(Some(lf))
}

fn collect(lf: LazyFrame, what: &str) -> anyhow::Result<DataFrame> {
    lf.collect().map_err(|e| anyhow::anyhow!("{what}: {e}"))
}

fn strs(df: &DataFrame, name: &str) -> anyhow::Result<Vec<String>> {
    let c = df.column(name)?.str()?.clone();
    Ok(c.iter().map(|v| v.unwrap_or("").to_string()).collect())
}

fn nums(df: &DataFrame, name: &str) -> anyhow::Result<Vec<f64>> {
    let c = df.column(name)?.cast(&DataType::Float64)?;
    Ok(c.f64()?.iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// Lifts and tonnes per machine and day (polars group_by), joined with the logs'.
fn days(dataset: &Path, f: &Filter) -> anyhow::Result<Vec<Day>> {
    let key = [col("machine_id"), col("date")];
    let mut out: BTreeMap<(String, String), Day> = BTreeMap::new();
    let day = |m: &str, d: &str| Day {
        machine_id: m.into(),
        date: d.into(),
        lifts: 0,
        tonnes: 0.0,
        logs: 0,
        failed_logs: 0,
    };
    if let Some(lf) = scan(dataset, "lifts", f)? {
        let lf = lf.group_by(key.clone()).agg([
            len().alias("lifts"),
            (col("payload_kg").sum() / lit(1000.0)).alias("tonnes"),
        ]);
        let df = collect(lf, "lifts per machine and day")?;
        let (m, d) = (strs(&df, "machine_id")?, strs(&df, "date")?);
        let (n, t) = (nums(&df, "lifts")?, nums(&df, "tonnes")?);
        for i in 0..df.height() {
            let e = out
                .entry((m[i].clone(), d[i].clone()))
                .or_insert_with(|| day(&m[i], &d[i]));
            e.lifts = n[i] as u64;
            e.tonnes = t[i];
        }
    }
    if let Some(lf) = scan(dataset, "logs", f)? {
        let lf = lf.group_by(key).agg([
            len().alias("logs"),
            col("error").is_not_null().sum().alias("failed"),
        ]);
        let df = collect(lf, "logs per machine and day")?;
        let (m, d) = (strs(&df, "machine_id")?, strs(&df, "date")?);
        let (n, bad) = (nums(&df, "logs")?, nums(&df, "failed")?);
        for i in 0..df.height() {
            let e = out
                .entry((m[i].clone(), d[i].clone()))
                .or_insert_with(|| day(&m[i], &d[i]));
            e.logs = n[i] as u64;
            e.failed_logs = bad[i] as u64;
        }
    }
    Ok(out.into_values().collect())
}

/// The two-sided 95 % quantile t(0.975, dof) of Student's t distribution (table values;
/// between rows the next smaller dof's, which is conservative).
pub fn t975(dof: usize) -> f64 {
    const T: [(usize, f64); 14] = [
        (1, 12.706),
        (2, 4.303),
        (3, 3.182),
        (4, 2.776),
        (5, 2.571),
        (6, 2.447),
        (7, 2.365),
        (8, 2.306),
        (10, 2.228),
        (15, 2.131),
        (20, 2.086),
        (30, 2.042),
        (60, 2.000),
        (120, 1.980),
    ];
    T.iter()
        .rev()
        .find(|(d, _)| *d <= dof)
        .map_or(f64::INFINITY, |(_, t)| *t)
}

/// Least-squares line y = a + b x: (b, standard error of b), with n >= 3.
pub fn line_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = x.len();
    if n < 3 {
        return None;
    }
    let mx = x.iter().sum::<f64>() / n as f64;
    let my = y.iter().sum::<f64>() / n as f64;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let b = x
        .iter()
        .zip(y)
        .map(|(a, c)| (a - mx) * (c - my))
        .sum::<f64>()
        / sxx;
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(a, c)| (c - my - b * (a - mx)).powi(2))
        .sum();
    Some((b, (rss / (n - 2) as f64 / sxx).sqrt()))
}

/// Empty-bucket drift per machine from the logs' empty levels.
fn drift(dataset: &Path, f: &Filter, o: &Options) -> anyhow::Result<Vec<Drift>> {
    let Some(lf) = scan(dataset, "logs", f)? else {
        return Ok(Vec::new());
    };
    let lf = lf
        .filter(
            col("empty_level_kg")
                .is_not_null()
                .and(col("start_epoch_s").is_not_null()),
        )
        .select([
            col("machine_id"),
            col("date"),
            col("start_epoch_s"),
            col("empty_level_kg"),
        ])
        .sort(["machine_id", "start_epoch_s"], Default::default());
    let df = collect(lf, "empty levels")?;
    let (m, d) = (strs(&df, "machine_id")?, strs(&df, "date")?);
    let (t, e) = (nums(&df, "start_epoch_s")?, nums(&df, "empty_level_kg")?);
    let empties = empty_lifts(dataset, f, o.empty_kg)?;
    let mut out = Vec::new();
    let mut i = 0;
    while i < m.len() {
        let j = (i..m.len()).find(|&j| m[j] != m[i]).unwrap_or(m.len());
        let days: Vec<f64> = t[i..j].iter().map(|v| (v - t[i]) / 86_400.0).collect();
        let span = days.last().copied().unwrap_or(0.0);
        let fit = line_fit(&days, &e[i..j]);
        let change = fit.map(|(b, se)| (b * span, se * span));
        let tq = t975((j - i).saturating_sub(2));
        let warning = change.and_then(|(c, u)| {
            (c.abs() > tq * u && u > 0.0).then(|| {
                format!(
                    "the empty bucket's reading moved {c:+.1} kg (+- {u:.1} kg, beyond t = {tq:.2} standard errors) from {} to {}: check the pressure sensors and recalibrate",
                    d[i],
                    d[j - 1]
                )
            })
        });
        out.push(Drift {
            machine_id: m[i].clone(),
            logs: j - i,
            first_date: d[i].clone(),
            last_date: d[j - 1].clone(),
            mean_empty_kg: e[i..j].iter().sum::<f64>() / (j - i) as f64,
            slope_kg_per_day: fit.map(|f| f.0),
            change_kg: change.map(|c| c.0),
            change_u_kg: change.map(|c| c.1),
            empty_lifts: empties.get(&m[i]).copied().unwrap_or(0),
            warning,
            points: t[i..j]
                .iter()
                .zip(&e[i..j])
                .map(|(t, e)| (t / 86_400.0, *e))
                .collect(),
        });
        i = j;
    }
    Ok(out)
}

fn empty_lifts(dataset: &Path, f: &Filter, empty_kg: f64) -> anyhow::Result<BTreeMap<String, u64>> {
    let Some(lf) = scan(dataset, "lifts", f)? else {
        return Ok(BTreeMap::new());
    };
    let lf = lf
        .filter(col("payload_kg").lt(lit(empty_kg)))
        .group_by([col("machine_id")])
        .agg([len().alias("n")]);
    let df = collect(lf, "empty lifts")?;
    let (m, n) = (strs(&df, "machine_id")?, nums(&df, "n")?);
    Ok(m.into_iter().zip(n.into_iter().map(|v| v as u64)).collect())
}

/// Each ticket against the machine's last truck ending at most `window_s` before it.
fn tickets(dataset: &Path, f: &Filter, window_s: f64) -> anyhow::Result<Vec<TicketCheck>> {
    let (Some(tl), Some(tr)) = (
        scan(dataset, "scale_tickets", f)?,
        scan(dataset, "trucks", f)?,
    ) else {
        return Ok(Vec::new());
    };
    let sort = |lf: LazyFrame, by: &str| lf.sort(["machine_id", by], Default::default());
    let tk = collect(sort(tl, "time_epoch_s"), "scale tickets")?;
    let tr = collect(
        sort(tr.filter(col("end_epoch_s").is_not_null()), "end_epoch_s"),
        "trucks",
    )?;
    let (tm, tend) = (strs(&tr, "machine_id")?, nums(&tr, "end_epoch_s")?);
    let (tlog, tno) = (strs(&tr, "log_path")?, nums(&tr, "truck")?);
    let (tkg, tu) = (nums(&tr, "total_kg")?, nums(&tr, "total_u_kg")?);
    let (km, kt) = (strs(&tk, "machine_id")?, nums(&tk, "time_epoch_s")?);
    let (ktime, kid, knet) = (
        strs(&tk, "time")?,
        strs(&tk, "ticket_truck")?,
        nums(&tk, "net_kg")?,
    );
    let mut out = Vec::new();
    for i in 0..tk.height() {
        let hit = (0..tr.height())
            .filter(|&j| tm[j] == km[i] && tend[j] <= kt[i] && kt[i] - tend[j] <= window_s)
            .max_by(|&a, &b| tend[a].total_cmp(&tend[b]));
        let err = hit.map(|j| tkg[j] - knet[i]);
        out.push(TicketCheck {
            machine_id: km[i].clone(),
            time: ktime[i].clone(),
            ticket_truck: kid[i].clone(),
            net_kg: knet[i],
            log_path: hit.map(|j| tlog[j].clone()),
            truck: hit.map(|j| tno[j] as i64),
            weighed_kg: hit.map(|j| tkg[j]),
            weighed_u_kg: hit.map(|j| tu[j]),
            error_kg: err,
            error_pct: err.filter(|_| knet[i] > 0.0).map(|e| 100.0 * e / knet[i]),
        });
    }
    Ok(out)
}

fn outliers(dataset: &Path, f: &Filter) -> anyhow::Result<Vec<Outlier>> {
    let Some(lf) = scan(dataset, "lifts", f)? else {
        return Ok(Vec::new());
    };
    let lf = lf
        .select([
            col("machine_id"),
            col("log_path"),
            col("lift"),
            col("payload_kg"),
            col("payload_u_kg"),
        ])
        .sort(["machine_id", "log_path", "lift"], Default::default());
    let df = collect(lf, "lifts")?;
    let (m, p) = (strs(&df, "machine_id")?, strs(&df, "log_path")?);
    let (l, kg, u) = (
        nums(&df, "lift")?,
        nums(&df, "payload_kg")?,
        nums(&df, "payload_u_kg")?,
    );
    let mut med: BTreeMap<&str, Vec<f64>> = BTreeMap::new();
    for i in 0..m.len() {
        med.entry(&m[i]).or_default().push(u[i]);
    }
    let med: BTreeMap<&str, f64> = med
        .into_iter()
        .map(|(k, mut v)| {
            v.sort_by(f64::total_cmp);
            (k, v[v.len() / 2])
        })
        .collect();
    let mut out = Vec::new();
    for i in 0..m.len() {
        let why = if kg[i] < -3.0 * u[i] {
            format!("payload {:.1} kg below -3 u ({:.1} kg)", kg[i], -3.0 * u[i])
        } else if u[i] > 3.0 * med[m[i].as_str()] {
            format!(
                "u {:.1} kg over 3x the machine's median u ({:.1} kg)",
                u[i],
                med[m[i].as_str()]
            )
        } else {
            continue;
        };
        out.push(Outlier {
            machine_id: m[i].clone(),
            log_path: p[i].clone(),
            lift: l[i] as i64,
            payload_kg: kg[i],
            payload_u_kg: u[i],
            why,
        });
    }
    Ok(out)
}

/// Every summary of the dataset under the filter.
pub fn summarise(dataset: &Path, f: &Filter, o: &Options) -> anyhow::Result<Summary> {
    if !dataset.join("logs").is_dir() {
        anyhow::bail!(
            "{}: not a batch dataset (no logs/ table; make one with `loadercal batch MANIFEST --out {}`)",
            dataset.display(),
            dataset.display()
        );
    }
    let days = days(dataset, f)?;
    let tickets = tickets(dataset, f, o.ticket_window_s)?;
    let errs: Vec<f64> = tickets.iter().filter_map(|t| t.error_pct).collect();
    let mean = (!errs.is_empty()).then(|| errs.iter().sum::<f64>() / errs.len() as f64);
    let sd = mean.filter(|_| errs.len() > 1).map(|m| {
        (errs.iter().map(|e| (e - m).powi(2)).sum::<f64>() / (errs.len() - 1) as f64).sqrt()
    });
    Ok(Summary {
        dataset: dataset.display().to_string(),
        lifts: days.iter().map(|d| d.lifts).sum(),
        tonnes: days.iter().map(|d| d.tonnes).sum(),
        logs: days.iter().map(|d| d.logs).sum(),
        failed_logs: days.iter().map(|d| d.failed_logs).sum(),
        drift: drift(dataset, f, o)?,
        outliers: outliers(dataset, f)?,
        ticket_error_mean_pct: mean,
        ticket_error_sd_pct: sd,
        tickets,
        days,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_fit_finds_its_slope() {
        // y = 2 + 3 x exactly: slope 3, standard error 0.
        let x = [0.0, 1.0, 2.0, 3.0];
        let y: Vec<f64> = x.iter().map(|v| 2.0 + 3.0 * v).collect();
        let (b, se) = line_fit(&x, &y).unwrap();
        assert!((b - 3.0).abs() < 1e-12 && se < 1e-12);
        // Residuals +1, -1, -1, +1 about y = 0: slope 0, se = sqrt(4 / 2 / 5) = 0.632.
        let (b, se) = line_fit(&x, &[1.0, -1.0, -1.0, 1.0]).unwrap();
        assert!(b.abs() < 1e-12 && (se - (0.4f64).sqrt()).abs() < 1e-12);
        assert!(line_fit(&x[..2], &y[..2]).is_none());
        // Student's t: 4.303 at 2 dof, 2.228 at 10, 2.228 at 12 (the row below), 1.980 far out.
        assert_eq!(
            (t975(2), t975(10), t975(12), t975(1000)),
            (4.303, 2.228, 2.228, 1.98)
        );
    }
}
