//! Writing a sweep's results: one CSV of every row, a Markdown table per knob, and a
//! log-log plot of error against time per knob (SVG, [`super::svg`]).

use super::stats::ErrorStats;
use super::svg::{render, Plot, Series};
use super::sweep::Row;
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;

const CSV_HEADER: &str = "scene,knob,value,seeds,photons,map_bytes,build_s,build_rss_mib,\
render_s,render_rss_mib,map_rms,map_bias,map_noise,irr_rms,irr_max,irr_bias,irr_worst_bias,\
irr_noise,status";

fn opt(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v:.6e}"))
}

fn mib(v: Option<u64>) -> Option<f64> {
    v.map(|b| b as f64 / (1u64 << 20) as f64)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
    } else {
        s.to_string()
    }
}

/// Every row as CSV.
pub fn csv(rows: &[Row]) -> String {
    let mut s = String::from(CSV_HEADER);
    s.push('\n');
    for r in rows {
        let m = r.map_error;
        let i = r.irradiance;
        let _ = writeln!(
            s,
            "{},{},{},{},{:.0},{:.0},{:.4},{},{},{},{},{},{},{},{},{},{},{},{}",
            csv_field(&r.scene),
            csv_field(&r.knob),
            csv_field(&r.value),
            r.seeds,
            r.photons,
            r.map_bytes,
            r.build_s,
            opt(mib(r.build_rss)),
            opt(r.render_s),
            opt(mib(r.render_rss)),
            opt(m.map(|m| m.rms)),
            opt(m.map(|m| m.bias)),
            opt(m.and_then(|m| m.noise)),
            opt(i.map(|i| i.rms)),
            opt(i.map(|i| i.max)),
            opt(i.map(|i| i.bias)),
            opt(i.map(|i| i.worst_bias)),
            opt(i.and_then(|i| i.noise)),
            csv_field(&r.status),
        );
    }
    s
}

fn pct(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{:+.2}", 100.0 * v))
}

fn pct_abs(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{:.2}", 100.0 * v))
}

fn secs(v: Option<f64>) -> String {
    v.map_or("-".to_string(), |v| format!("{v:.3}"))
}

fn mib_text(v: Option<u64>) -> String {
    mib(v).map_or("-".to_string(), |v| format!("{v:.0}"))
}

/// The Markdown tables, one per knob, in the order the rows came.
pub fn markdown(rows: &[Row], titles: &[(String, String)]) -> String {
    let mut s = String::new();
    let mut knobs: Vec<&str> = Vec::new();
    for r in rows {
        if !knobs.contains(&r.knob.as_str()) {
            knobs.push(&r.knob);
        }
    }
    for knob in knobs {
        let title = titles
            .iter()
            .find(|t| t.0 == knob)
            .map_or(knob, |t| t.1.as_str());
        let _ = writeln!(s, "### `{knob}`: {title}\n");
        s.push_str(
            "| scene | value | photons | map KiB | build s | build MiB | render s | render MiB \
             | map err % (rms / bias) | irr rms % | irr max % | irr bias % | worst sensor bias % \
             | noise % | status |\n",
        );
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in rows.iter().filter(|r| r.knob == knob) {
            let m: Option<ErrorStats> = r.map_error;
            let i = r.irradiance;
            let status = if r.status.len() > 80 {
                format!(
                    "{}...",
                    &r.status[..r.status.floor_char_boundary_compat(80)]
                )
            } else {
                r.status.clone()
            };
            let _ = writeln!(
                s,
                "| {} | {} | {:.0} | {:.0} | {:.3} | {} | {} | {} | {} / {} | {} | {} | {} | {} | {} | {} |",
                r.scene,
                r.value,
                r.photons,
                r.map_bytes / 1024.0,
                r.build_s,
                mib_text(r.build_rss),
                secs(r.render_s),
                mib_text(r.render_rss),
                pct_abs(m.map(|m| m.rms)),
                pct(m.map(|m| m.bias)),
                pct_abs(i.map(|i| i.rms)),
                pct_abs(i.map(|i| i.max)),
                pct(i.map(|i| i.bias)),
                pct_abs(i.map(|i| i.worst_bias)),
                pct_abs(i.and_then(|i| i.noise)),
                status.replace('|', "/"),
            );
        }
        s.push('\n');
    }
    s
}

/// `str::floor_char_boundary` is not stable: the largest char boundary at or below `i`.
trait CharBoundary {
    fn floor_char_boundary_compat(&self, i: usize) -> usize;
}

impl CharBoundary for String {
    fn floor_char_boundary_compat(&self, i: usize) -> usize {
        (0..=i.min(self.len()))
            .rev()
            .find(|&k| self.is_char_boundary(k))
            .unwrap_or(0)
    }
}

/// Knobs that change only the render (`rtrace` options), not the map.
const RENDER_KNOBS: [&str; 7] = [
    "bandwidth",
    "bias",
    "threshold",
    "radius",
    "gather",
    "cache",
    "classic",
];

/// The plots of one knob: the sensors' irradiance error against build + render time, and the
/// map's own error against build time. `None` when a plot would be empty.
pub fn plots(rows: &[Row], knob: &str, title: &str) -> (Option<String>, Option<String>) {
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows.iter().filter(|r| r.knob == knob) {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    let series = |pick: &dyn Fn(&Row) -> Option<(f64, f64)>| -> Vec<Series> {
        scenes
            .iter()
            .map(|scene| Series {
                name: scene.to_string(),
                points: rows
                    .iter()
                    .filter(|r| r.knob == knob && r.scene == *scene)
                    .filter_map(|r| pick(r).map(|(x, y)| (x, y, r.value.clone())))
                    .collect(),
            })
            .filter(|s| !s.points.is_empty())
            .collect()
    };
    // Knobs of the render alone are plotted against the render's time (the map is the same).
    let render_only = RENDER_KNOBS.contains(&knob);
    let irr = series(&|r| {
        let i = r.irradiance?;
        let t = if render_only {
            r.render_s?
        } else {
            r.build_s + r.render_s?
        };
        Some((t, i.rms))
    });
    let map = series(&|r| Some((r.build_s, r.map_error?.rms)));
    let irr_plot = (!irr.is_empty()).then(|| {
        render(&Plot {
            title: format!("{knob}: sensor irradiance error vs time"),
            x_label: if render_only {
                "rtrace wall time (s)".into()
            } else {
                "mkpmap + rtrace wall time (s)".into()
            },
            y_label: format!("relative RMS error ({title})"),
            series: irr,
        })
    });
    let map_plot = (!map.is_empty()).then(|| {
        render(&Plot {
            title: format!("{knob}: photon map error vs build time"),
            x_label: "mkpmap wall time (s)".into(),
            y_label: "relative RMS error of the map's flux".into(),
            series: map,
        })
    });
    (irr_plot, map_plot)
}

/// Writes `text` to `path` beside and renames it into place.
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp~");
    std::fs::write(&tmp, text).with_context(|| format!("cannot write {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("cannot rename to {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(value: &str, rms: f64) -> Row {
        Row {
            scene: "furnace50".into(),
            knob: "photons".into(),
            value: value.into(),
            seeds: 2,
            bandwidth: 50,
            photons: 1000.0,
            map_bytes: 22000.0,
            build_s: 0.5,
            build_rss: Some(10 << 20),
            render_s: Some(0.1),
            render_rss: None,
            map_error: Some(ErrorStats {
                rms,
                max: rms,
                bias: -rms,
                worst_bias: rms,
                noise: None,
                samples: 2,
            }),
            irradiance: None,
            status: "ok, with a comma".into(),
        }
    }

    #[test]
    fn csv_has_one_line_per_row_and_quotes_commas() {
        let text = csv(&[row("1k", 0.1), row("10k", 0.03)]);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 3);
        assert_eq!(lines[0], CSV_HEADER);
        assert!(lines[1].ends_with("\"ok, with a comma\""));
        assert_eq!(
            lines[0].split(',').count(),
            lines[2].rsplit_once(",\"").unwrap().0.split(',').count() + 1
        );
    }

    #[test]
    fn markdown_and_plots_cover_the_knob() {
        let rows = [row("1k", 0.1), row("10k", 0.03)];
        let md = markdown(&rows, &[("photons".into(), "photon count".into())]);
        assert!(md.contains("### `photons`: photon count"));
        assert_eq!(md.matches("| furnace50 |").count(), 2);
        let (irr, map) = plots(&rows, "photons", "photon count");
        assert!(irr.is_none());
        assert_eq!(map.unwrap().matches("<circle").count(), 2);
    }
}
