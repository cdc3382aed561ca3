//! The Monte Carlo figures of a campaign directory: mean/min/max curves of its
//! `curves.csv`.

use std::path::Path;

use super::backend::ensure_font;
use super::draw::draw_all;
use super::figure::{figure, skip, Band, Line, Panel, Planned, BLUE, DARK, GREY, ORANGE, PURPLE};
use super::{PlotError, PlotReport};
use crate::monte_carlo::{read_campaign, read_records, LandingAggregate};
use crate::outputs::Inputs;
use crate::series::CHANNELS;

/// `curves.csv` of a campaign: time, runs present, and per channel mean/min/max.
struct Curves {
    time_s: Vec<f64>,
    runs: Vec<f64>,
    /// Per channel of [`CHANNELS`]: (mean, min, max) columns, `None` if the file has none.
    channels: Vec<Option<[Vec<f64>; 3]>>,
}

impl Curves {
    fn channel(&self, name: &str) -> Option<&[Vec<f64>; 3]> {
        let k = CHANNELS.iter().position(|c| *c == name)?;
        self.channels.get(k)?.as_ref()
    }
}

const CAMPAIGN_HELP: &str =
    "pass the output directory of `sil monte-carlo --out DIR` (or of `sil mc-merge`); a campaign that stopped before its aggregate has no curves.csv: re-run `sil mc-merge` on it";

fn read_curves(path: &Path) -> Result<Curves, PlotError> {
    let bad = |reason: String| {
        PlotError::Campaign {
        path: path.to_owned(),
        reason,
        help: "curves.csv is written by `sil monte-carlo` / `sil mc-merge`: re-run `sil mc-merge` on the campaign to write it anew",
    }
    };
    let mut reader = csv::Reader::from_path(path).map_err(|e| PlotError::Campaign {
        path: path.to_owned(),
        reason: format!("cannot read curves.csv: {e}"),
        help: CAMPAIGN_HELP,
    })?;
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("cannot read the header line: {e}")))?
        .clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let time_col = col("time_s").ok_or_else(|| bad("no `time_s` column in the header line".to_owned()))?;
    let runs_col = col("runs");
    let chan_cols: Vec<Option<[usize; 3]>> = CHANNELS
        .iter()
        .map(|c| {
            Some([
                col(&format!("{c}_mean"))?,
                col(&format!("{c}_min"))?,
                col(&format!("{c}_max"))?,
            ])
        })
        .collect();
    let mut curves = Curves {
        time_s: Vec::new(),
        runs: Vec::new(),
        channels: chan_cols
            .iter()
            .map(|c| c.map(|_| [Vec::new(), Vec::new(), Vec::new()]))
            .collect(),
    };
    for (i, record) in reader.records().enumerate() {
        let line = i + 2;
        let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
        let cell = |c: usize| -> Result<f64, PlotError> {
            let s = record.get(c).unwrap_or("");
            s.trim().parse::<f64>().map_err(|_| {
                bad(format!(
                    "line {line}, column `{}`: {s:?} is not a number",
                    headers.get(c).unwrap_or("?")
                ))
            })
        };
        curves.time_s.push(cell(time_col)?);
        curves.runs.push(match runs_col {
            Some(c) => cell(c)?,
            None => f64::NAN,
        });
        for (cols, out) in chan_cols.iter().zip(curves.channels.iter_mut()) {
            if let (Some(cols), Some(out)) = (cols, out.as_mut()) {
                for (c, v) in cols.iter().zip(out.iter_mut()) {
                    v.push(cell(*c)?);
                }
            }
        }
    }
    if curves.time_s.is_empty() {
        return Err(bad("no data row: the campaign aggregated no run".to_owned()));
    }
    Ok(curves)
}

/// Title, y label and thesis reference of a campaign channel.
fn channel_info(name: &str) -> (&'static str, &'static str, &'static str) {
    match name {
        "altitude_m" => ("Altitude", "h [m]", ""),
        "lateral_offset_m" => ("Lateral offset from the nominal ground track", "offset [m]", ""),
        "delta_a_cmd_m" => ("Asymmetric deflection commanded", "δa [m]", ""),
        "nav_position_error_m" => ("Navigation position error", "error [m]", ""),
        "nav_velocity_error_mps" => ("Navigation velocity error", "error [m/s]", ""),
        "nav_heading_error_deg" => ("Navigation heading error", "error [deg]", ""),
        "wind_prediction_error_pct" => ("Wind forward-prediction error", "error [%]", " (thesis Fig. 13.12)"),
        "density_error_pct" => ("Density estimation percentage error", "e [%]", " (thesis Fig. 13.14)"),
        "camera_alpha_x_mrad" => ("Camera pointing α_x", "α_x [mrad]", ""),
        "camera_alpha_y_mrad" => ("Camera pointing α_y", "α_y [mrad]", ""),
        "wind_error_mps" => ("Wind estimation error", "error [m/s]", ""),
        "wind_error_predicted_mps" => ("Predicted wind estimation error", "error [m/s]", ""),
        _ => ("Campaign channel", "value", ""),
    }
}

fn runs_note(curves: &Curves) -> String {
    let finite: Vec<f64> = curves.runs.iter().copied().filter(|r| r.is_finite()).collect();
    match (finite.first(), finite.last()) {
        (Some(a), Some(b)) if a != b => format!("{a} runs at t = 0, {b} at the last step (runs that landed drop out)"),
        (Some(a), _) => format!("{a} runs at every step"),
        _ => "runs per step not recorded".to_owned(),
    }
}

/// Draw the Monte Carlo curves of the campaign directory `dir` (its `curves.csv`, and
/// the scenario name from `aggregate.json` when readable) into `out_dir`: `wind_error`
/// (mean/min/max of the wind-estimation error with the mean predicted error, thesis
/// Fig. 13.4/13.8), `touchdown_scatter` (the runs' touchdowns about the target with the
/// CEP50 and CEP90 circles, from the run records, when the runs have miss distances) and
/// one mean/min/max figure per other channel of [`CHANNELS`] that has data.
pub fn plot_campaign(dir: &Path, out_dir: &Path) -> Result<PlotReport, PlotError> {
    let font = ensure_font()?;
    if !dir.is_dir() {
        return Err(PlotError::Campaign {
            path: dir.to_owned(),
            reason: if dir.exists() {
                "not a directory"
            } else {
                "no such directory"
            }
            .to_owned(),
            help: CAMPAIGN_HELP,
        });
    }
    let curves_path = dir.join("curves.csv");
    if !curves_path.is_file() {
        return Err(PlotError::Campaign {
            path: dir.to_owned(),
            reason: "no curves.csv in the campaign directory".to_owned(),
            help: CAMPAIGN_HELP,
        });
    }
    let mut inputs = Inputs::new();
    inputs
        .add("the campaign's", &curves_path)
        .add("the campaign's", &dir.join("aggregate.json"));
    let curves = read_curves(&curves_path)?;
    let scenario = std::fs::read_to_string(dir.join("aggregate.json"))
        .ok()
        .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
        .and_then(|v| v.get("scenario").and_then(|s| s.as_str()).map(str::to_owned))
        .unwrap_or_else(|| {
            dir.file_name()
                .map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned())
        });

    inputs.add("the campaign's", &dir.join("campaign.json"));
    let mut planned = vec![
        campaign_wind_error(&curves, &scenario),
        touchdown_scatter(dir, &scenario),
    ];
    for name in CHANNELS {
        if name == "wind_error_mps" || name == "wind_error_predicted_mps" {
            continue;
        }
        planned.push(campaign_channel(&curves, &scenario, name));
    }
    let (figures, skipped) = draw_all(planned, font, out_dir, &inputs)?;
    Ok(PlotReport {
        source: dir.to_owned(),
        out_dir: out_dir.to_owned(),
        scenario,
        figures,
        skipped,
        ground_track_end: None,
        damage: None,
        font: font.path.clone(),
    })
}

fn mean_min_max_panel(curves: &Curves, cols: &[Vec<f64>; 3], title: &str, y_label: &str) -> Panel {
    let t = &curves.time_s;
    let [mean, min, max] = cols;
    Panel::new(title, "Time [s]", y_label)
        .band(Band::vertical(
            "",
            GREY,
            t.iter().zip(min).zip(max).map(|((&t, &lo), &hi)| (t, lo, hi)),
        ))
        .line(Line::series("min/max error", GREY, t.iter().copied().zip(min.iter().copied())).thin_stroke())
        .line(Line::series("", GREY, t.iter().copied().zip(max.iter().copied())).thin_stroke())
        .line(Line::series(
            "average error",
            BLUE,
            t.iter().copied().zip(mean.iter().copied()),
        ))
}

fn campaign_wind_error(curves: &Curves, scenario: &str) -> Planned {
    const NAME: &str = "wind_error";
    const TITLE: &str = "Monte Carlo simulation of wind field estimation";
    let Some(cols) = curves.channel("wind_error_mps") else {
        return skip(NAME, TITLE, "curves.csv has no wind_error_mps_mean/_min/_max columns");
    };
    if !cols[0].iter().any(|v| v.is_finite()) {
        return skip(
            NAME,
            TITLE,
            "the campaign's runs have no wind estimate (wind_error_mps is NaN in every row)",
        );
    }
    let mut panel = mean_min_max_panel(curves, cols, TITLE, "error [m/s]");
    let predicted = curves.channel("wind_error_predicted_mps").map(|p| {
        Line::series(
            "predicted error",
            ORANGE,
            curves.time_s.iter().copied().zip(p[0].iter().copied()),
        )
    });
    let has_predicted = predicted.as_ref().is_some_and(|l| !l.is_empty());
    if let Some(l) = predicted {
        panel = panel.line(l);
    }
    figure(
        NAME,
        &format!("Wind estimation error — {scenario} (Monte Carlo)"),
        format!(
            "Norm of the wind-estimation error over the runs of the campaign per 1 s step: average, and min/max (grey band) (thesis Fig. 13.4, 13.8); {}; {}. From curves.csv.",
            if has_predicted {
                "orange: the predicted 1-σ error of 13.14, averaged over the runs"
            } else {
                "no predicted error recorded"
            },
            runs_note(curves)
        ),
        vec![panel],
    )
}

fn campaign_channel(curves: &Curves, scenario: &str, name: &'static str) -> Planned {
    let (title, y_label, reference) = channel_info(name);
    let Some(cols) = curves.channel(name) else {
        return skip(name, title, format!("curves.csv has no {name}_mean/_min/_max columns"));
    };
    if !cols[0].iter().any(|v| v.is_finite()) {
        return skip(
            name,
            title,
            format!("the channel does not apply to this campaign ({name} is NaN in every row)"),
        );
    }
    let mut panel = mean_min_max_panel(curves, cols, title, y_label);
    // Not an error channel: plain labels.
    if !name.contains("error") {
        for l in &mut panel.lines {
            l.label = l.label.replace(" error", "");
        }
    }
    figure(
        name,
        &format!("{title} — {scenario} (Monte Carlo)"),
        format!(
            "{title} over the runs of the campaign per 1 s step: mean, and min/max (grey band){reference}; {}. Channel {name} of curves.csv.",
            runs_note(curves)
        ),
        vec![panel],
    )
}

/// Name of the campaign's touchdown figure.
pub const TOUCHDOWN_SCATTER_FIGURE: &str = "touchdown_scatter";

/// The touchdowns of the runs about the target (`miss_north_m`, `miss_east_m` of the run
/// records) with the CEP50 and CEP90 circles of `aggregate.json` (the same computation,
/// [`LandingAggregate::from_records`]).
fn touchdown_scatter(dir: &Path, scenario: &str) -> Planned {
    const TITLE: &str = "Touchdown dispersion about the target";
    let records = match read_campaign(dir).and_then(|c| read_records(dir, &c)) {
        Ok(r) => r,
        Err(e) => {
            return skip(
                TOUCHDOWN_SCATTER_FIGURE,
                TITLE,
                format!("the run records cannot be read: {e}"),
            )
        }
    };
    let miss: Vec<(f64, f64)> = records
        .iter()
        .filter_map(|r| {
            let s = r.summary.as_ref()?;
            Some((s.get("miss_north_m")?.as_f64()?, s.get("miss_east_m")?.as_f64()?))
        })
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    let agg = LandingAggregate::from_records(&records);
    let (Some(cep50), Some(cep90), Some(n)) = (agg.miss_cep50_m, agg.miss_cep90_m, agg.runs_with_miss) else {
        return skip(
            TOUCHDOWN_SCATTER_FIGURE,
            TITLE,
            "no run has a miss distance (miss_distance_m is null: not guidance mode landing_site, or no touchdown)",
        );
    };
    let panel = Panel::new(TITLE, "miss North [m]", "miss East [m]")
        .line(Line::circle(&format!("CEP50 {cep50:.1} m"), BLUE, (0.0, 0.0), cep50))
        .line(Line::circle(&format!("CEP90 {cep90:.1} m"), ORANGE, (0.0, 0.0), cep90))
        .scatter(&format!("touchdown of a run ({n})"), PURPLE, miss.iter().copied())
        .marker("target", "target".to_owned(), DARK, (0.0, 0.0));
    figure(
        TOUCHDOWN_SCATTER_FIGURE,
        &format!("Touchdowns — {scenario} (Monte Carlo)"),
        format!(
            "Touchdown of each run relative to its target (miss North along x, miss East along y, from the run records), {n} of {} runs with a miss distance; circles: CEP50 (median miss) and CEP90 (90th percentile) as in aggregate.json (the axes are not to the same scale); largest miss {:.1} m, {} runs within 1 km, {} retargeted.",
            records.len(),
            agg.miss_max_m.unwrap_or(f64::NAN),
            agg.runs_within_1km.unwrap_or(0),
            agg.runs_retargeted.unwrap_or(0),
        ),
        vec![panel],
    )
}
