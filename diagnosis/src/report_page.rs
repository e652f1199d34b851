//! report.html of a diagnosis: the terminal summary (verdict, flagged places, ladder), the
//! residual figures inlined with links to their PNG and SVG, and links to report.json and the
//! improved model file.

use std::fmt::Write as _;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page: `summary` (the terminal text) and each figure's (file stem, SVG text).
pub fn page(title: &str, summary: &str, figures: &[(String, String)]) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title>\n<style>\
         body{{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}}\
         pre{{font-size:0.85em;overflow-x:auto}}figure{{margin:1.5em 0}}\
         figcaption{{font-size:0.85em;color:#555}}svg{{max-width:100%;height:auto}}</style></head><body>\n\
         <h1>{t}</h1>\n<pre>{}</pre>\n",
        esc(summary),
        t = esc(title)
    );
    for (stem, svg) in figures {
        let body = svg.find("<svg").map(|i| &svg[i..]).unwrap_or(svg);
        let stem = esc(stem);
        let _ = writeln!(h, "<figure>{body}<figcaption><a href=\"{stem}.png\">{stem}.png</a> · <a href=\"{stem}.svg\">{stem}.svg</a></figcaption></figure>");
    }
    h.push_str("<p><a href=\"report.json\">report.json</a> · <a href=\"improved-model.toml\">improved-model.toml</a></p>\n</body></html>\n");
    h
}
