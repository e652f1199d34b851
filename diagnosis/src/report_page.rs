//! report.html of a diagnosis: the terminal summary (verdict, flagged places, ladder), the
//! residual figures inlined with links to their PNG and SVG, and links to report.json and the
//! improved model file.

use maud::html;
use reports::html::{document, figure};

const STYLE: &str = "body{font-family:sans-serif;margin:2em auto;max-width:1000px;color:#222}\
pre{font-size:0.85em;overflow-x:auto}figure{margin:1.5em 0}\
figcaption{font-size:0.85em;color:#555}svg{max-width:100%;height:auto}";

/// The page: `summary` (the terminal text) and each figure's (file stem, SVG text).
pub fn page(title: &str, summary: &str, figures: &[(String, String)]) -> String {
    let body = html! {
        h1 { (title) }
        pre { (summary) }
        @for (stem, svg) in figures {
            (figure(stem, svg))
        }
        p {
            a href="report.json" { "report.json" } " · "
            a href="improved-model.toml" { "improved-model.toml" }
        }
    };
    document(title, STYLE, body)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_has_the_summary_each_figure_and_the_links() {
        let figures = [(
            "residual-y".to_string(),
            "<?xml?>\n<svg><path/></svg>".to_string(),
        )];
        let h = page(
            "Diagnosis of r.csv against m.toml",
            "verdict: ok\n  line 2",
            &figures,
        );
        assert!(
            h.contains("<h1>Diagnosis of r.csv against m.toml</h1>"),
            "{h}"
        );
        assert!(h.contains("<pre>verdict: ok\n  line 2</pre>"), "{h}");
        assert!(h.contains("<figure><svg><path/></svg><figcaption><a href=\"residual-y.png\">"));
        assert!(
            h.contains("<a href=\"report.json\">report.json</a> · "),
            "{h}"
        );
        assert!(h.contains("<a href=\"improved-model.toml\">improved-model.toml</a>"));
    }

    #[test]
    fn a_hostile_recording_and_summary_are_escaped() {
        let hostile = "<script>&\"'";
        let escaped = "&lt;script&gt;&amp;&quot;'";
        let title = format!("Diagnosis of {hostile} against {hostile}");
        let h = page(&title, hostile, &[]);
        assert!(!h.contains("<script"), "{h}");
        let t = format!("Diagnosis of {escaped} against {escaped}");
        assert!(h.contains(&format!("<title>{t}</title>")), "{h}");
        assert!(
            h.contains(&format!("<h1>{t}</h1><pre>{escaped}</pre>")),
            "{h}"
        );
    }
}
