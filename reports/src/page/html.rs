//! The text of report.html: heading, the metrics table, the notes, the inlined figures with
//! links to their PNG and SVG, the recordings and summary.json, the comparisons.

use super::RunView;
use std::fmt::Write;

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}\
table{border-collapse:collapse;font-size:0.9em}td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}\
th:first-child,td:first-child{text-align:left}.pass{color:#1a7f37;font-weight:bold}.fail,.error{color:#c00;font-weight:bold}.ungated{color:#8a6d00;font-weight:bold}\
figure{margin:1.5em 0}figcaption{font-size:0.85em;color:#555}svg{max-width:100%;height:auto}";

/// The page; `inline` holds each figure's stem and SVG text, in page order.
pub fn page(view: &RunView<'_>, ps: &[(String, f64)], inline: &[(String, String)]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>{STYLE}</style></head><body>\n<h1>{}</h1>\n<p>{}</p>\n",
        esc(view.title),
        esc(view.title),
        esc(&view.subtitle)
    );
    table(&mut h, view, ps);
    h.push_str("<ul>\n");
    for c in &view.controllers {
        for n in &c.notes {
            let _ = writeln!(h, "<li><b>{}</b>: {}</li>", esc(c.name), esc(n));
        }
    }
    h.push_str("</ul>\n");
    for (stem, svg) in inline {
        let body = svg.find("<svg").map(|i| &svg[i..]).unwrap_or(svg);
        let stem = esc(stem);
        let _ = writeln!(h, "<figure>{body}<figcaption><a href=\"{stem}.png\">{stem}.png</a> · <a href=\"{stem}.svg\">{stem}.svg</a></figcaption></figure>");
    }
    h.push_str("<p>");
    for c in &view.controllers {
        let _ = write!(
            h,
            "<a href=\"{}\">{}</a> · ",
            esc(c.recording),
            esc(c.recording)
        );
    }
    h.push_str("<a href=\"summary.json\">summary.json</a></p>\n");
    for l in &view.footer_lines {
        let _ = writeln!(h, "<p>{}</p>", esc(l));
    }
    h.push_str("</body></html>\n");
    h
}

fn table(h: &mut String, view: &RunView<'_>, ps: &[(String, f64)]) {
    h.push_str("<table><tr><th>controller</th><th>ITSE [cm² s²]</th><th>ISE [cm² s]</th><th>IAE [cm s]</th><th>ITAE [cm s²]</th><th>RMS e [cm]</th><th>max |e| [cm]</th><th>max |e| after transient [cm]</th><th>TV(u) [steps]</th><th>reversals</th><th>ps</th><th>verdict</th></tr>\n");
    for c in &view.controllers {
        let m = c.metrics;
        let p = ps
            .iter()
            .find(|(n, _)| n == c.name)
            .map(|(_, p)| format!("{p:.3}"))
            .unwrap_or_else(|| "-".into());
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{:.1}</td><td>{:.4}</td><td>{:.3}</td><td>{:.1}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.0}</td><td>{}</td><td>{p}</td><td class=\"{}\">{}</td></tr>",
            esc(c.name), m.itse_cm2_s2, m.ise_cm2_s, m.iae_cm_s, m.itae_cm_s2, m.rms_error_cm, m.max_abs_error_cm,
            m.max_abs_error_after_transient_cm, m.tv_u_steps, m.reversals, esc(c.verdict), esc(c.verdict)
        );
    }
    h.push_str("</table>\n");
}
