//! What every HTML page of the bench shares (a run's report.html, the index of `tidebench check`,
//! the diagnosis's report.html): the document around a page's body, and an inlined figure with
//! links to its PNG and SVG. The pages are maud templates: every string spliced into them is
//! escaped (`&`, `<`, `>`, `"`; attributes are always double-quoted), unless it is marked
//! [`PreEscaped`], which only a page's own CSS and the SVG the chart writer drew are.

use maud::{html, Markup, PreEscaped, DOCTYPE};

/// The page as text: the doctype, `<head>` with `title` and the page's own CSS `style`, and
/// `body` (which starts with its own heading); a newline ends the file.
pub fn document(title: &str, style: &str, body: Markup) -> String {
    let mut page = html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                title { (title) }
                // CSS is raw text in HTML (an escape in it would not be decoded); it is a constant
                // of the page, never input.
                style { (PreEscaped(style)) }
            }
            body { (body) }
        }
    }
    .into_string();
    page.push('\n');
    page
}

/// A `<figure>`: the SVG inlined (from its `<svg` tag on, without the XML prologue) and a caption
/// linking `<stem>.png` and `<stem>.svg`.
pub fn figure(stem: &str, svg: &str) -> Markup {
    let body = svg.find("<svg").map(|i| &svg[i..]).unwrap_or(svg);
    let (png, svg_file) = (format!("{stem}.png"), format!("{stem}.svg"));
    html! {
        figure {
            // the chart writer's own markup (plotters escapes the text it draws)
            (PreEscaped(body))
            figcaption {
                a href=(png) { (png) } " · " a href=(svg_file) { (svg_file) }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_document_escapes_its_title_and_keeps_its_style() {
        let page = document("a<b", "td>th{x:1}", html! { h1 { "a<b" } });
        assert!(page.starts_with("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"));
        assert!(page.contains("<title>a&lt;b</title><style>td>th{x:1}</style>"));
        assert!(page.ends_with("<body><h1>a&lt;b</h1></body></html>\n"));
    }

    #[test]
    fn a_figure_inlines_the_svg_and_escapes_its_stem() {
        let f = figure("e\"&", "<?xml version=\"1.0\"?>\n<svg><text>x</text></svg>").into_string();
        assert_eq!(
            f,
            "<figure><svg><text>x</text></svg><figcaption>\
             <a href=\"e&quot;&amp;.png\">e&quot;&amp;.png</a> · \
             <a href=\"e&quot;&amp;.svg\">e&quot;&amp;.svg</a></figcaption></figure>"
        );
    }
}
