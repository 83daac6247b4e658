//! The report as HTML, through maud templates: every text escaped by the template, equations
//! as MathML, descriptions as Markdown.

use maud::{DOCTYPE, Markup, PreEscaped, html};

use super::model::{ModelReport, as_printed};

const STYLE: &str = "body{font-family:sans-serif;max-width:960px;margin:2em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}\
.about td,.about th{text-align:left}\
math[display=block]{margin:.3em 0;overflow-x:auto}img{max-width:100%;height:auto}\
figure{margin:1em 0}figcaption{font-size:13px;color:#555}section{border-top:2px solid #ddd;margin-top:2em}\
details{margin:.5em 0}";

/// Markdown (a model's documentation) as HTML.
fn markdown(text: &str) -> Markup {
    let mut out = String::new();
    let options = pulldown_cmark::Options::ENABLE_TABLES;
    pulldown_cmark::html::push_html(&mut out, pulldown_cmark::Parser::new_ext(text, options));
    PreEscaped(out)
}

/// `left = right` as a MathML block.
fn equation(left: &str, right: &str) -> Markup {
    PreEscaped(format!(
        "<math display=\"block\"><mrow>{left}<mo>=</mo>{right}</mrow></math>"
    ))
}

fn summary(reports: &[ModelReport]) -> Markup {
    html! {
        table {
            tr { th { "model" } th { "source" } th { "seed's table" } }
            @for r in reports {
                tr {
                    td { a href={ "#" (r.id) } { (r.id) } }
                    td { (r.source) }
                    td {
                        @match r.reproduced {
                            Some(true) => "reproduced digit for digit",
                            Some(false) => "NOT reproduced",
                            None => "none printed",
                        }
                    }
                }
            }
        }
    }
}

fn section(r: &ModelReport) -> Markup {
    html! {
        section id=(r.id) {
            h2 { (r.title) }
            p {
                b { (r.id) } " — " (r.source) "; presets " (r.presets.join(", "))
                "; coordinates " code { (r.coordinates.join(", ")) }
                "; inputs " code { (r.inputs.join(", ")) } "."
                @if let Some(p) = &r.parameters_from {
                    " Parameters from " code { (p) } "."
                }
            }
            div.about { (markdown(&r.description)) }
            details {
                summary { "Equations of motion (derived), " (r.equations.len()) " expressions" }
                @if !r.shared.is_empty() {
                    p { "where" }
                    @for (name, def) in &r.shared { (equation(name, def)) }
                }
                @for (left, right) in &r.equations { (equation(left, right)) }
            }
            @for t in &r.frequencies {
                h3 { "Natural frequencies, preset " (t.preset) }
                table {
                    tr {
                        th { "mode" } th { "ω [rad/s]" } th { "f [Hz]" }
                        @if t.rows.first().is_some_and(|row| row.seed.is_some()) {
                            th { "seed ω" } th { "seed f" } th { "as printed?" }
                        }
                    }
                    @for row in &t.rows {
                        tr {
                            td { (row.mode) }
                            td { (as_printed(row.omega)) }
                            td { (as_printed(row.freq)) }
                            @if let Some(s) = &row.seed {
                                td { (s.omega) }
                                td { (s.freq) }
                                td {
                                    (if s.same { "yes" } else { "NO" })
                                    " (Δω = " (format!("{:.1e}", row.omega - s.omega))
                                    ", Δf = " (format!("{:.1e}", row.freq - s.freq)) ")"
                                }
                            }
                        }
                    }
                }
            }
            @if let Some(d) = &r.damped {
                h3 { "Damped modes" }
                table {
                    tr { th { "mode" } th { "ω" sub { "n" } " [rad/s]" } th { "ζ" } th { "f" sub { "d" } " [Hz]" } }
                    @for (k, (wn, zeta, fd)) in d.modes.iter().enumerate() {
                        tr {
                            td { (k + 1) }
                            td { (format!("{wn:.4}")) }
                            td { (format!("{zeta:.4}")) }
                            td { (format!("{fd:.4}")) }
                        }
                    }
                }
                @if !d.real_roots.is_empty() {
                    p {
                        "Overdamped (real) roots [1/s]: "
                        (d.real_roots.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", "))
                    }
                }
            }
            @if let Some(e) = &r.exposure {
                h3 { "Vibration exposure (" (e.weighting) ")" }
                p {
                    "The " (e.path) " acceleration ratio of " code { (e.response) }
                    ", weighted by " (e.weighting) ", at the reference excitation: a sinusoidal input acceleration of 1 m/s² r.m.s. at "
                    (e.frequency_hz) " Hz, simulated for " (e.duration_s) " s from the linearised steady state and weighted sample by sample (the weighting filter starting from rest)."
                }
                table {
                    tr { th { "quantity" } th { "value" } }
                    tr { td { "weighted r.m.s. in steady state, |W·H| × 1 m/s²" } td { (format!("{:.4} m/s²", e.a_w_steady)) } }
                    tr { td { "a_w of the simulated history" } td { (format!("{:.4} m/s²", e.a_w)) } }
                    tr { td { "MTVV (τ = 1 s)" } td { (format!("{:.4} m/s²", e.mtvv)) } }
                    tr { td { "VDV of the history" } td { (format!("{:.4} m/s^1.75", e.vdv)) } }
                    tr { td { "crest factor" } td { (format!("{:.3}", e.crest_factor)) } }
                    tr { td { "A(8), 8 h a day at the steady state" } td { (format!("{:.4} m/s²", e.a8)) } }
                }
                table {
                    tr { th { "Directive 2002/44/EC" } th { "value" } th { "over 8 h" } th { "reached after" } }
                    @for (q, k, v, reached, hours) in &e.directive {
                        tr {
                            td { (q) " " (k) " value" }
                            td { (v) (if q == "VDV" { " m/s^1.75" } else { " m/s²" }) }
                            td { (if *reached { "reached" } else { "not reached" }) }
                            td { (format!("{hours:.2} h")) }
                        }
                    }
                }
            }
            @if let Some(p) = &r.path {
                h3 { "Equilibria along " (p.parameter) }
                p {
                    "Static equilibrium at each value, searched from the previous one; the "
                    "multipliers λ are the constraint forces (λ" sub { "k" } " of a contact in N, "
                    "positive pressing"
                    @if !p.contacts.is_empty() { ", negative where the contact would pull" }
                    "), the frequencies those of the undamped modes about it."
                }
                table {
                    tr {
                        th { (p.parameter) " [" (p.unit) "]" }
                        th { "λ" }
                        th { "f [Hz]" }
                        th { "bundles carrying load [N]" }
                    }
                    @for row in &p.rows {
                        tr {
                            td { (format!("{:.1}", row.value)) }
                            td { (row.multipliers.iter().map(|l| format!("{l:.1}")).collect::<Vec<_>>().join(", ")) }
                            td { (row.freq_hz.iter().map(|f| format!("{f:.2}")).collect::<Vec<_>>().join(", ")) }
                            td { (row.loaded.iter().map(|(n, f)| format!("{n} {f:.0}")).collect::<Vec<_>>().join(", ")) }
                        }
                    }
                }
            }
            @for f in &r.figures {
                figure {
                    img src=(f.file) alt=(f.caption) width="900" height="620";
                    figcaption { (f.caption) }
                }
            }
        }
    }
}

/// The whole page for `reports`.
pub fn page(reports: &[ModelReport]) -> String {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                title { "biovib report" }
                style { (PreEscaped(STYLE)) }
            }
            body {
                h1 { "biovib: the seed's biomechanical vibration models" }
                p {
                    "Every model is written as energies; its equations are derived symbolically and its analysis computed by biovib "
                    (env!("CARGO_PKG_VERSION"))
                    ". Published tables are compared as the seed prints them (4 decimals). Each model's section documents where the seed is ambiguous or inconsistent, and the reading taken."
                }
                h2 { "Summary" }
                (summary(reports))
                @for r in reports { (section(r)) }
            }
        }
    }
    .into_string()
}
