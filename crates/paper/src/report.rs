//! Reports read back from a results folder: the stability table in the
//! layout of the paper's Table III, ours beside the paper's.

use arrow_array::{Array, BooleanArray, Float64Array, Int64Array};
use flexlink_results::layout::{part_files, Table};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use std::collections::BTreeMap;
use std::path::Path;

/// One cell read back.
#[derive(Clone, Debug, PartialEq)]
pub struct StabilityCell {
    /// Rigid ratio (fraction).
    pub ratio: f64,
    /// Elements per link.
    pub elements: i64,
    /// EA (N).
    pub ea: f64,
    /// Predicted step (s).
    pub predicted: Option<f64>,
    /// Verified stable step (s).
    pub stable: Option<f64>,
    /// Verified unstable step (s).
    pub unstable: Option<f64>,
    /// Paper's step (s).
    pub paper: Option<f64>,
    /// Verified by simulation.
    pub verified: bool,
}

/// Reads every stability cell of results folder `dir`.
pub fn read_stability(dir: &Path) -> Result<Vec<StabilityCell>, String> {
    let mut cells = Vec::new();
    for p in part_files(&Table::Stability.dir(dir)).map_err(|e| e.to_string())? {
        let f = std::fs::File::open(&p).map_err(|e| format!("{}: {e}", p.display()))?;
        let r = ParquetRecordBatchReaderBuilder::try_new(f)
            .map_err(|e| format!("{}: {e}", p.display()))?;
        for b in r.build().map_err(|e| e.to_string())? {
            let b = b.map_err(|e| e.to_string())?;
            let need = |n: &str| {
                b.column_by_name(n)
                    .ok_or_else(|| format!("{}: no column {n}", p.display()))
            };
            let f64c = |n: &str| -> Result<Float64Array, String> {
                need(n)?
                    .as_any()
                    .downcast_ref::<Float64Array>()
                    .cloned()
                    .ok_or_else(|| format!("{n} is not Float64"))
            };
            // link 1's rigid ratio, EA and mesh: the grid's parameters when
            // it has them, else the resolved scenario's fields
            let either = |a: &str, b: &str| f64c(a).or_else(|_| f64c(b));
            let (ea, pred, st, un, pap) = (
                either("ea", "link1_ea")?,
                f64c("dt_predicted")?,
                f64c("dt_stable")?,
                f64c("dt_unstable")?,
                f64c("dt_paper")?,
            );
            let ratio: Vec<f64> = match f64c("rigid_ratio") {
                Ok(r) => r.values().to_vec(),
                Err(_) => {
                    let (left, length) = (f64c("link1_rigid_left")?, f64c("link1_length")?);
                    left.values()
                        .iter()
                        .zip(length.values())
                        .map(|(l, n)| l / n)
                        .collect()
                }
            };
            let el = need("elements_per_link")
                .or_else(|_| need("link1_elements"))?
                .as_any()
                .downcast_ref::<Int64Array>()
                .cloned()
                .ok_or("elements_per_link is not Int64")?;
            let ver = need("verified")?
                .as_any()
                .downcast_ref::<BooleanArray>()
                .cloned()
                .ok_or("verified is not Boolean")?;
            let opt =
                |a: &Float64Array, i: usize| if a.is_null(i) { None } else { Some(a.value(i)) };
            for i in 0..b.num_rows() {
                cells.push(StabilityCell {
                    ratio: ratio[i],
                    elements: el.value(i),
                    ea: ea.value(i),
                    predicted: opt(&pred, i),
                    stable: opt(&st, i),
                    unstable: opt(&un, i),
                    paper: opt(&pap, i),
                    verified: !ver.is_null(i) && ver.value(i),
                });
            }
        }
    }
    Ok(cells)
}

fn fmt(v: Option<f64>) -> String {
    v.map(|x| format!("{x:.2e}")).unwrap_or_else(|| "—".into())
}

/// The stability table of a folder in the paper's layout: one row per rigid
/// ratio, one column group per element count, "ours (paper)".
pub fn stability_table(dir: &Path) -> Result<String, String> {
    let cells = read_stability(dir)?;
    let mut by_ea: BTreeMap<u64, Vec<&StabilityCell>> = BTreeMap::new();
    for c in &cells {
        by_ea.entry(c.ea.to_bits()).or_default().push(c);
    }
    let mut s = String::new();
    for (ea_bits, cs) in by_ea {
        let ea = f64::from_bits(ea_bits);
        let mut els: Vec<i64> = cs.iter().map(|c| c.elements).collect();
        els.sort();
        els.dedup();
        let mut ratios: Vec<f64> = cs.iter().map(|c| c.ratio).collect();
        ratios.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
        ratios.dedup();
        s.push_str(&format!(
            "RK4 stable step (s), EA = {ea:.3e} N: verified stable step [prediction if not verified, marked *] (paper's Table III)\n"
        ));
        s.push_str(&format!("{:>10}", "Lr/Lbm %"));
        for e in &els {
            s.push_str(&format!(" | {:>22}", format!("{e} elements per link")));
        }
        s.push('\n');
        for r in &ratios {
            s.push_str(&format!("{:>10.2}", r * 100.0));
            for e in &els {
                let c = cs.iter().find(|c| c.elements == *e && c.ratio == *r);
                let txt = match c {
                    Some(c) if c.verified && c.stable.is_some() => {
                        format!("{} ({})", fmt(c.stable), fmt(c.paper))
                    }
                    Some(c) => format!("{}* ({})", fmt(c.predicted), fmt(c.paper)),
                    None => "".into(),
                };
                s.push_str(&format!(" | {txt:>22}"));
            }
            s.push('\n');
        }
    }
    Ok(s)
}
