//! `report.html`: one self-contained page (inline CSS and SVG, no external resources) with the
//! scenario, the metrics side by side, the findings with their numbers, the robustness table
//! and the figures.

use std::fmt::Write;

use smcbench_analysis::findings::{Finding, Status};
use smcbench_analysis::fmt::{finding_share, finding_value, metric, num};
use smcbench_analysis::CompareSummary;
use smcbench_sim::METRICS;

use crate::figures::figure_caption;

pub use crate::escape::esc;

/// A finding's verdict cell: its CSS class and HTML ("not evaluated" with the reason).
pub fn verdict(f: &Finding) -> (&'static str, String) {
    match f.status {
        Status::Holds => ("holds", "holds".into()),
        Status::Fails => ("fails", "does not hold".into()),
        Status::NotEvaluated => (
            "noteval",
            format!(
                "not evaluated<br><span class=\"muted\">{}</span>",
                esc(f.reason.as_deref().unwrap_or(""))
            ),
        ),
    }
}

/// The CSS class of a robustness cell: holds on at least half the seeds, else not
/// evaluated on every seed, else fails.
fn share_class(f: &Finding) -> &'static str {
    if f.share >= 0.5 {
        "holds"
    } else if f.not_evaluated_share >= 1.0 {
        "noteval"
    } else {
        "fails"
    }
}

pub(crate) const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1180px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{font-size:1.7em;margin-bottom:.2em}h2{border-bottom:2px solid #ddd;padding-bottom:.2em;margin-top:2em}\
table{border-collapse:collapse;margin:1em 0;font-size:.93em}th,td{border:1px solid #ccc;padding:.3em .6em;text-align:left;vertical-align:top}\
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums}\
.holds{color:#1a7f37;font-weight:600}.fails{color:#c62828;font-weight:600}.noteval{color:#6a6a6a;font-weight:600}\
figure{margin:1.5em 0}figure svg{width:100%;height:auto;border:1px solid #eee}figcaption{color:#555;font-size:.92em}\
.muted{color:#666}code{background:#f5f5f5;padding:0 .2em}\
table#statistics td.num span{display:block;white-space:nowrap}table#statistics{font-size:.85em}\
table{display:block;max-width:100%;overflow-x:auto}td{overflow-wrap:anywhere}figure{max-width:100%}";

fn flatten(prefix: &str, v: &serde_json::Value, out: &mut Vec<(String, String)>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, x, out);
            }
        }
        other => out.push((
            prefix.to_string(),
            other.to_string().trim_matches('"').to_string(),
        )),
    }
}

/// The unit of a finding's value, from its key: a metric's (`energy_tsm` → V·s), or that of
/// the other quantities findings compare; `None` for the paper's eq. (27) value, whose unit
/// is the paper's.
pub fn value_unit(key: &str) -> Option<&'static str> {
    let metric = METRICS
        .iter()
        .filter(|m| key == m.name || key.starts_with(&format!("{}_", m.name)))
        .max_by_key(|m| m.name.len());
    let unit = match key {
        "noise_std" => "m",
        k if k.starts_with("gap_") => "V s",
        "later_settling_time" => "s",
        "predicted_amplitude" => "m",
        "predicted_omega" => "rad/s",
        "predicted_amplitude_paper" => return None,
        _ => metric?.unit,
    };
    Some(match unit {
        "V s" => "V·s",
        "-" => return None,
        u => u,
    })
}

/// The unit of every scenario key (`plant.mass` → `kg`), read from the comments of the
/// embedded default scenario (`mass = 0.538  # m [kg]`): the first `[…]` of a key's comment.
pub fn scenario_units() -> std::collections::HashMap<String, String> {
    let mut out = std::collections::HashMap::new();
    let mut section = String::new();
    for line in smcbench_sim::DEFAULT_SCENARIO.lines() {
        let line = line.trim();
        if let Some(rest) = line.strip_prefix('[') {
            section = rest.split(']').next().unwrap_or("").trim().to_string();
            continue;
        }
        let (Some((key, _)), Some((_, comment))) = (line.split_once('='), line.split_once('#'))
        else {
            continue;
        };
        let key = key.trim();
        if key.starts_with('#') || key.contains(' ') {
            continue;
        }
        let unit = comment
            .split_once('[')
            .and_then(|(_, r)| r.split_once(']'))
            .map(|(u, _)| u.trim().to_string());
        if let Some(u) = unit.filter(|u| !u.is_empty() && u != "-") {
            let full = if section.is_empty() {
                key.to_string()
            } else {
                format!("{section}.{key}")
            };
            out.insert(full, u);
        }
    }
    for kind in smcbench_sim::plants::PlantKind::ALL {
        for (k, u) in kind.section_units() {
            out.insert(k.to_string(), u.to_string());
        }
    }
    out
}

/// `text` percent-encoded for a `data:` URI (every byte but the unreserved ones).
pub fn percent_encode(text: &str) -> String {
    let mut out = String::with_capacity(text.len() * 3);
    for b in text.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            out.push(b as char);
        } else {
            let _ = write!(out, "%{b:02X}");
        }
    }
    out
}

/// What the two energies measure, with this comparison's numbers (HTML): E integrates
/// |u_sm| only; `energy_total` integrates |u_sm + u_gr|, which, when the feed-forward u_gr is
/// at least U, is u_gr·T plus the *signed* integral of u_sm.
pub fn energy_note(summary: &CompareSummary) -> String {
    let s = &summary.scenario;
    let (u_gr, u, t) = (s.nominal().feedforward, s.controller.amplitude, s.duration);
    let mut h = format!(
        "<b>Energy.</b> E (<code>energy</code>) = ∫|u_sm| dt integrates the sliding-mode part \
         of the input only (eq. (32), the paper's metric). <code>energy_total</code> = \
         ∫|u_sm + u_gr| dt adds the constant gravity feed-forward u_gr = {} V. ",
        num(u_gr)
    );
    if u_gr.abs() >= u {
        let net: Vec<String> = summary
            .controllers
            .iter()
            .map(|n| {
                let r = &summary.runs[n];
                let net = (r.energy_total - u_gr.abs() * r.duration) * u_gr.signum();
                format!("{} {} V·s", esc(n), num(net))
            })
            .collect();
        let identity = if u_gr >= 0.0 {
            "u_gr·T + ∫u_sm dt"
        } else {
            "|u_gr|·T − ∫u_sm dt"
        };
        let _ = write!(
            h,
            "Here |u_gr| ≥ U = {} V, so u = u_gr + u_sm never changes sign and \
             energy_total = {identity}: the feed-forward's {} V·s \
             over T = {} s plus the <em>signed</em> integral of u_sm (seed {}: {}). That is the \
             net push of the SM part against friction, cogging and the gravity residual, not \
             its switching effort (±U switching cancels out): a controller with a longer \
             transient pushes more, so its energy_total can be higher while its E is lower.",
            num(u),
            num(u_gr.abs() * t),
            num(t),
            summary.seed,
            net.join(", ")
        );
    } else {
        let _ = write!(
            h,
            "Here |u_gr| < U = {} V, so u changes sign and energy_total counts the switching \
             of u_sm on top of the feed-forward.",
            num(u)
        );
    }
    h
}

/// The report page for `summary`, with `(name, svg)` figures inlined.
pub fn html(summary: &CompareSummary, figures: &[(&str, &str)]) -> String {
    let s = &summary.scenario;
    let names = &summary.controllers;
    // the plant's units (a user plant's are its own: SI as the voice coil's)
    let kind = match &summary.custom_plant {
        Some(_) => smcbench_sim::plants::PlantKind::VoiceCoil,
        None => s.plant.kind,
    };
    let plant = match (&summary.custom_plant, s.plant.kind) {
        (Some(name), _) => format!(" · user plant <b>{}</b>", esc(name)),
        (None, k) if !k.is_voice_coil() => format!(" · plant <b>{}</b>", k.name()),
        _ => String::new(),
    };
    let mut h = String::with_capacity(1 << 20);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width,initial-scale=1\">\
<title>smcbench report: {}</title><style>{STYLE}</style></head><body>\n",
        esc(&s.name)
    );
    let _ = writeln!(
        h,
        "<header><h1>smcbench benchmark report</h1><p class=\"muted\">scenario <b>{}</b>{plant} · controllers {} · {} from {} · smcbench {}</p>\
<p>The paper's benchmark (Ruderman, IEEE VSS 2024) in simulation: {} on the same scenario and the same noise realization.</p></header>",
        esc(&s.name),
        esc(&names.join(", ")),
        if summary.seeds.len() == 1 {
            "1 seed".to_string()
        } else {
            format!("{} seeds", summary.seeds.len())
        },
        summary.seed,
        esc(&summary.version),
        esc(&names.join(" vs "))
    );
    // findings
    h.push_str("<section><h2>Findings</h2><table id=\"findings\"><thead><tr><th>#</th><th>finding</th><th>verdict (first seed)</th><th>share of seeds</th><th>numbers</th></tr></thead><tbody>\n");
    for f in &summary.findings {
        let vals: Vec<String> = f
            .values
            .iter()
            .map(|(k, v)| match (value_unit(k), v) {
                (Some(u), Some(_)) => {
                    let u = kind.unit(u);
                    format!("{} = {} {}", esc(k), finding_value(f, k), esc(&u))
                }
                _ => format!("{} = {}", esc(k), esc(&finding_value(f, k))),
            })
            .collect();
        let (class, verdict) = verdict(f);
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td class=\"{}\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            f.id,
            esc(&f.title),
            class,
            verdict,
            esc(&finding_share(f)),
            vals.join("<br>")
        );
    }
    h.push_str("</tbody></table>");
    if let Some(p) = &summary.prediction {
        let _ = write!(
            h,
            "<p>Harmonic balance (derived bound, docs/theory.md §4): ω̃ = {} rad/s ({} Hz), the paper's eq. (27) value {}, amplitude {} m, on-fraction {}.</p>",
            num(p.omega),
            num(p.freq_hz),
            num(p.amplitude_paper),
            num(p.amplitude),
            num(p.on_fraction)
        );
    }
    h.push_str("</section>\n");
    // metrics
    let _ = write!(h, "<section><h2>Metrics (seed {})</h2><table id=\"metrics\"><thead><tr><th>metric</th><th>unit</th>", summary.seed);
    for n in names {
        let _ = write!(h, "<th>{}</th>", esc(n));
    }
    h.push_str("</tr></thead><tbody>\n");
    for m in METRICS.iter().filter(|m| m.stat) {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td>",
            m.name,
            esc(&kind.unit(m.unit))
        );
        for n in names {
            let cell = esc(&metric(m, &summary.runs[n]));
            let _ = write!(h, "<td class=\"num\">{cell}</td>");
        }
        h.push_str("</tr>\n");
    }
    h.push_str("</tbody></table>\n");
    let _ = writeln!(h, "<p id=\"energy-note\">{}</p>", energy_note(summary));
    if summary.seeds.len() > 1 {
        let _ = write!(h, "<h3>Over {} seeds</h3><p class=\"muted\">mean ± standard deviation, [min, max], 95 % confidence interval of the mean (Student t).</p><table id=\"statistics\"><thead><tr><th>metric</th><th>unit</th>", summary.seeds.len());
        for n in names {
            let _ = write!(h, "<th>{}</th>", esc(n));
        }
        h.push_str("</tr></thead><tbody>\n");
        for m in METRICS.iter().filter(|m| m.stat) {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td>",
                m.name,
                esc(&kind.unit(m.unit))
            );
            for n in names {
                let cell = match summary.statistics[n].get(m.name).cloned().flatten() {
                    Some(st) => format!(
                        "<span>{} ± {}</span><span>[{}, {}]</span><span>CI [{}, {}]</span><span>n = {}</span>",
                        num(st.mean),
                        num(st.std),
                        num(st.min),
                        num(st.max),
                        num(st.ci95_lo),
                        num(st.ci95_hi),
                        st.n
                    ),
                    None => "–".into(),
                };
                let _ = write!(h, "<td class=\"num\">{cell}</td>");
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody></table>\n");
    }
    h.push_str("</section>\n");
    // robustness
    if !summary.robustness.is_empty() {
        h.push_str("<section><h2>Robustness</h2><p>The findings re-evaluated under variants of the scenario (same seeds): which conclusions depend on what.</p><table id=\"robustness\"><thead><tr><th>variant</th><th>change</th>");
        for f in &summary.findings {
            let _ = write!(h, "<th>finding {}</th>", f.id);
        }
        h.push_str("</tr></thead><tbody>\n<tr><td>default</td><td>none</td>");
        for f in &summary.findings {
            let _ = write!(
                h,
                "<td class=\"num {}\">{}</td>",
                share_class(f),
                esc(&finding_share(f))
            );
        }
        h.push_str("</tr>\n");
        for v in &summary.robustness {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{} (<code>{}</code>)</td>",
                esc(&v.id),
                esc(&v.description),
                esc(&v.set.join(" "))
            );
            for f in &v.findings {
                let _ = write!(
                    h,
                    "<td class=\"num {}\">{}</td>",
                    share_class(f),
                    esc(&finding_share(f))
                );
            }
            h.push_str("</tr>\n");
        }
        h.push_str("</tbody></table><p class=\"muted\">Cells give the share of seeds for which the finding holds (n/e: the share for which a number it needs is undefined, so it is not evaluated).</p></section>\n");
    }
    // figures
    h.push_str("<section><h2>Figures</h2>\n");
    for (name, svg) in figures {
        let _ = writeln!(
            h,
            "<figure id=\"fig-{name}\">{svg}<figcaption>{}</figcaption></figure>",
            esc(&figure_caption(name, s, summary.seed))
        );
    }
    h.push_str("</section>\n");
    // scenario
    let _ = writeln!(
        h,
        "<section><h2>Scenario</h2><p class=\"muted\">Every parameter of the run (SI units); \
         <a id=\"download-scenario\" download=\"{}.toml\" href=\"data:application/toml;charset=utf-8,{}\">download the scenario</a> \
         (TOML, with its unit comments) reruns it: <code>smcbench compare --scenario FILE</code>, or in Python <code>smcbench.compare(smcbench.Scenario.from_toml(FILE), …)</code>.</p>\
         <table id=\"scenario\"><thead><tr><th>key</th><th>value</th><th>unit</th></tr></thead><tbody>",
        esc(&s.name.replace(|c: char| !c.is_ascii_alphanumeric() && c != '-' && c != '_', "_")),
        percent_encode(&s.to_annotated_toml())
    );
    let mut rows = Vec::new();
    if let Ok(v) = serde_json::to_value(s) {
        flatten("", &v, &mut rows);
    }
    let units = scenario_units();
    let kind = s.plant.kind;
    for (k, v) in rows {
        let unit = units.get(&k).map(String::as_str).unwrap_or("");
        // the voice coil's own keys keep theirs; the rest are in the plant's units
        let voice_coil_key =
            k.starts_with("plant.") && !["plant.x0", "plant.v0"].contains(&k.as_str());
        let unit = if voice_coil_key {
            unit.to_string()
        } else {
            kind.unit(unit)
        };
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td class=\"num\">{}</td><td>{}</td></tr>",
            esc(&k),
            esc(&v),
            esc(&unit)
        );
    }
    h.push_str("</tbody></table></section>\n</body></html>\n");
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escaping() {
        assert_eq!(esc("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }

    fn percent_decode(s: &str) -> String {
        let b = s.as_bytes();
        let mut out = Vec::new();
        let mut i = 0;
        while i < b.len() {
            if b[i] == b'%' {
                out.push(u8::from_str_radix(&s[i + 1..i + 3], 16).unwrap());
                i += 3;
            } else {
                out.push(b[i]);
                i += 1;
            }
        }
        String::from_utf8(out).unwrap()
    }

    fn report() -> (CompareSummary, String) {
        report_over(1)
    }

    fn report_over(seeds: u64) -> (CompareSummary, String) {
        use smcbench_analysis::compare::{compare, CompareOptions};
        use smcbench_sim::{ControllerKind, ValidScenario};
        let mut s = ValidScenario::paper_default().into_inner();
        s.duration = 0.2;
        s.metrics.steady_from = 0.1;
        s.seed = 7;
        let c = compare(
            &s.validate().unwrap(),
            &[ControllerKind::Tsm.into(), ControllerKind::EsSosmc.into()],
            &CompareOptions {
                seeds,
                robustness: false,
                traces: false,
                ..Default::default()
            },
        )
        .unwrap();
        let page = html(&c.summary, &[]);
        (c.summary, page)
    }

    #[test]
    fn statistics_over_seeds_carry_their_units() {
        let (_, page) = report_over(3);
        let stats = &page[page.find("id=\"statistics\"").expect("a statistics table")..];
        assert!(stats.starts_with("id=\"statistics\"><thead><tr><th>metric</th><th>unit</th>"));
        for row in [
            "<tr><td>energy</td><td>V s</td>",
            "<tr><td>settling_time</td><td>s</td>",
        ] {
            assert!(stats.contains(row), "{row}: {}", &stats[..600]);
        }
    }

    #[test]
    fn the_download_link_gives_back_the_scenario_of_the_report() {
        let (summary, page) = report();
        let href = page
            .split("id=\"download-scenario\"")
            .nth(1)
            .and_then(|r| {
                r.split("href=\"data:application/toml;charset=utf-8,")
                    .nth(1)
            })
            .and_then(|r| r.split('"').next())
            .unwrap();
        let toml = percent_decode(href);
        assert!(toml.contains("# T [s]"), "the unit comments are kept");
        let back = smcbench_sim::Scenario::from_toml(&toml, "download", &[]).unwrap();
        assert_eq!(back.into_inner(), summary.scenario);
    }

    #[test]
    fn numbers_in_the_report_carry_their_units() {
        let (_, page) = report();
        for row in [
            "<td>duration</td><td class=\"num\">0.2</td><td>s</td>",
            "<td>plant.mass</td><td class=\"num\">0.538</td><td>kg</td>",
            "<td>sensor.noise_std</td><td class=\"num\">0.0000458</td><td>m</td>",
        ] {
            assert!(page.contains(row), "{row}");
        }
        assert_eq!(value_unit("energy_tsm"), Some("V·s"));
        assert_eq!(value_unit("ss_rms_measured_es_sosmc"), Some("m"));
        assert_eq!(value_unit("chatter_freq_tsm"), Some("rad/s"));
        assert_eq!(value_unit("gap_at_end"), Some("V·s"));
        assert!(page.contains(" V·s<br>") || page.contains(" V·s</td>"));
        // every table scrolls inside itself, so the page never scrolls sideways
        assert!(STYLE.contains("table{display:block;max-width:100%;overflow-x:auto}"));
    }
}
