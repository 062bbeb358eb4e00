//! The report's content model and its rendering as one HTML page that needs no network: the
//! figures are SVG files beside it, referenced by relative path, so the folder is kept whole.

use std::fmt::Write as _;

/// One claim of the thesis, checked against what we measured.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Claim {
    /// The statement, in our words, with the thesis section.
    pub statement: String,
    /// What the thesis reports (its outcome, as a sentence).
    pub thesis: String,
    /// What we measured (numbers).
    pub measured: String,
    /// Whether the claim holds in our simulator.
    pub holds: bool,
}

/// A figure: image files relative to the report folder.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FigureRef {
    /// The SVG (shown) …
    pub svg: String,
    /// … and the PNG (linked).
    pub png: String,
    /// Caption.
    pub caption: String,
}

/// A table of numbers.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Table {
    /// Caption.
    pub caption: String,
    /// Column headers.
    pub header: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

/// One section of the report: a thesis figure group.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Section {
    /// Anchor id.
    pub id: String,
    /// Heading.
    pub title: String,
    /// Which thesis figures it reproduces.
    pub figures_of_thesis: String,
    /// Explanatory paragraphs (plain text; blank line separates paragraphs).
    pub text: String,
    /// Figures.
    pub figures: Vec<FigureRef>,
    /// Tables.
    pub tables: Vec<Table>,
    /// Claims.
    pub claims: Vec<Claim>,
}

/// The whole report.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct Report {
    /// Title.
    pub title: String,
    /// Key–value facts on how it was produced (version, date, command, mode, seeds).
    pub provenance: Vec<(String, String)>,
    /// Parameter tables.
    pub parameters: Vec<Table>,
    /// Sections in order.
    pub sections: Vec<Section>,
}

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// Escapes text for HTML and renders the one piece of Markdown the sections' text uses:
/// `` `code` `` spans (issue 14: the backticks showed literally). An unpaired backtick stays.
pub fn rich(s: &str) -> String {
    let parts: Vec<&str> = s.split('`').collect();
    // An even number of parts means an odd number of backticks: the last one is unpaired.
    let paired = if parts.len().is_multiple_of(2) {
        parts.len() - 2
    } else {
        parts.len() - 1
    };
    let mut o = String::with_capacity(s.len() + 16);
    for (i, part) in parts.iter().enumerate() {
        if i % 2 == 1 && i <= paired {
            let _ = write!(o, "<code>{}</code>", esc(part));
        } else {
            if i > paired {
                o.push('`');
            }
            o.push_str(&esc(part));
        }
    }
    o
}

const CSS: &str = "
body{font-family:-apple-system,'Segoe UI',DejaVu Sans,Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#1d1d1f;line-height:1.45}
h1{font-size:1.8em;margin-bottom:.2em}h2{margin-top:2.2em;border-bottom:2px solid #ddd;padding-bottom:.2em}
.sub{color:#555;margin-top:0}
table{border-collapse:collapse;margin:.8em 0 1.4em;font-size:.92em}
th,td{border:1px solid #d0d0d0;padding:.3em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}td.num{text-align:right;font-variant-numeric:tabular-nums;font-family:DejaVu Sans Mono,Menlo,Consolas,monospace}
caption{caption-side:top;text-align:left;font-weight:600;padding-bottom:.3em}
figure{margin:1em 0 1.8em}figure img{max-width:100%;border:1px solid #e3e3e3}
figcaption{color:#444;font-size:.92em}
.holds{color:#0a7a2f;font-weight:700}.fails{color:#b3261e;font-weight:700}
.summary{background:#f7f9fc;border:1px solid #d8e0ee;padding:.6em 1em;border-radius:6px}
nav ul{columns:2;list-style:none;padding-left:0}code{background:#f3f3f3;padding:0 .2em}
";

fn is_number(s: &str) -> bool {
    let t = s.trim_start_matches(['−', '-', '+']);
    !t.is_empty()
        && t.chars().next().is_some_and(|c| c.is_ascii_digit())
        && s.parse::<f64>().is_ok()
}

fn table_html(out: &mut String, t: &Table) {
    out.push_str("<table>");
    if !t.caption.is_empty() {
        let _ = write!(out, "<caption>{}</caption>", rich(&t.caption));
    }
    out.push_str("<tr>");
    for h in &t.header {
        let _ = write!(out, "<th>{}</th>", rich(h));
    }
    out.push_str("</tr>");
    for r in &t.rows {
        out.push_str("<tr>");
        for c in r {
            let class = if is_number(c) { " class=\"num\"" } else { "" };
            let _ = write!(out, "<td{class}>{}</td>", rich(c));
        }
        out.push_str("</tr>");
    }
    out.push_str("</table>\n");
}

fn paragraphs(out: &mut String, text: &str) {
    for p in text.split("\n\n").map(str::trim).filter(|p| !p.is_empty()) {
        let _ = writeln!(out, "<p>{}</p>", rich(p));
    }
}

/// Renders the report as HTML (no scripts, no external resources; images by relative path).
/// The section titles carry their own numbers ("1.", "2a."), so the contents are an unnumbered
/// list (issue 14: "1. 1. Fixed duty cycles").
pub fn render(r: &Report) -> String {
    let mut o = String::new();
    let _ = write!(
        o,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width, initial-scale=1\"><title>{}</title><style>{CSS}</style></head><body>\n",
        esc(&r.title)
    );
    let _ = writeln!(o, "<h1>{}</h1>", esc(&r.title));
    let total: usize = r.sections.iter().map(|s| s.claims.len()).sum();
    let held: usize = r
        .sections
        .iter()
        .flat_map(|s| &s.claims)
        .filter(|c| c.holds)
        .count();
    let _ = writeln!(
        o,
        "<p class=\"summary\"><b>{held} of {total} checked claims hold</b> in our simulator. Claims that do not hold are findings, reported with their numbers in their sections.</p>"
    );
    let failing: Vec<(&Section, &Claim)> = r
        .sections
        .iter()
        .flat_map(|s| s.claims.iter().filter(|c| !c.holds).map(move |c| (s, c)))
        .collect();
    if !failing.is_empty() {
        o.push_str("<p>Not holding:</p><ul>");
        for (s, c) in failing {
            let _ = write!(
                o,
                "<li><a href=\"#{}\">{}</a>: {}</li>",
                esc(&s.id),
                esc(&s.title),
                rich(&c.statement)
            );
        }
        o.push_str("</ul>\n");
    }
    o.push_str("<table>");
    for (k, v) in &r.provenance {
        let _ = write!(o, "<tr><th>{}</th><td>{}</td></tr>", esc(k), rich(v));
    }
    o.push_str("</table>\n<nav><h3>Contents</h3><ul>");
    for s in &r.sections {
        let _ = write!(
            o,
            "<li><a href=\"#{}\">{}</a></li>",
            esc(&s.id),
            esc(&s.title)
        );
    }
    o.push_str("<li><a href=\"#parameters\">Parameters</a></li></ul></nav>\n");
    for s in &r.sections {
        let _ = writeln!(
            o,
            "<section id=\"{}\"><h2>{}</h2>",
            esc(&s.id),
            esc(&s.title)
        );
        if !s.figures_of_thesis.is_empty() {
            let _ = writeln!(
                o,
                "<p class=\"sub\">Thesis: {}</p>",
                rich(&s.figures_of_thesis)
            );
        }
        paragraphs(&mut o, &s.text);
        if !s.claims.is_empty() {
            let _ = write!(
                o,
                "<table><caption>Claims</caption><tr><th>claim</th><th>thesis</th><th>measured here</th><th>verdict</th></tr>"
            );
            for c in &s.claims {
                let (class, verdict) = if c.holds {
                    ("holds", "holds")
                } else {
                    ("fails", "does not hold")
                };
                let _ = write!(
                    o,
                    "<tr><td>{}</td><td>{}</td><td>{}</td><td class=\"{class}\">{verdict}</td></tr>",
                    rich(&c.statement),
                    rich(&c.thesis),
                    rich(&c.measured)
                );
            }
            o.push_str("</table>\n");
        }
        for f in &s.figures {
            let _ = writeln!(
                o,
                "<figure><img src=\"{}\" alt=\"{}\" loading=\"lazy\"><figcaption>{} (<a href=\"{}\">PNG</a>, <a href=\"{}\">SVG</a>)</figcaption></figure>",
                esc(&f.svg),
                esc(&f.caption.replace('`', "")),
                rich(&f.caption),
                esc(&f.png),
                esc(&f.svg)
            );
        }
        for t in &s.tables {
            table_html(&mut o, t);
        }
        o.push_str("</section>\n");
    }
    o.push_str("<section id=\"parameters\"><h2>Parameters</h2>");
    for t in &r.parameters {
        table_html(&mut o, t);
    }
    o.push_str("</section>\n</body></html>\n");
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_escaped_self_contained_html() {
        let r = Report {
            title: "T <&>".into(),
            sections: vec![Section {
                id: "s1".into(),
                title: "One".into(),
                claims: vec![Claim {
                    statement: "a < b".into(),
                    thesis: "x".into(),
                    measured: "1 < 2".into(),
                    holds: false,
                }],
                figures: vec![FigureRef {
                    svg: "s1/a.svg".into(),
                    png: "s1/a.png".into(),
                    caption: "c".into(),
                }],
                ..Section::default()
            }],
            ..Report::default()
        };
        let h = render(&r);
        assert!(
            h.contains("T &lt;&amp;&gt;")
                && h.contains("a &lt; b")
                && h.contains("0 of 1 checked claims hold")
        );
        assert!(
            h.contains("src=\"s1/a.svg\"")
                && !h.contains("http://")
                && !h.contains("https://")
                && !h.contains("<script")
        );
    }

    /// Issue 14: the sections' text showed literal Markdown backticks (sections 2, 3, 8), and
    /// the contents numbered titles that carry their own numbers ("1. 1. Fixed duty cycles").
    #[test]
    fn code_spans_render_and_titles_are_numbered_once() {
        assert_eq!(
            rich("`impadm sweep` runs a < b"),
            "<code>impadm sweep</code> runs a &lt; b"
        );
        assert_eq!(rich("a `b` c `d"), "a <code>b</code> c `d");
        let r = Report {
            sections: vec![Section {
                id: "fixed".into(),
                title: "1. Fixed duty cycles".into(),
                text: "`impadm stability` computes ρ.\n\nSee `maps/*_optimal.csv`.".into(),
                claims: vec![Claim {
                    statement: "with `n = 1`".into(),
                    thesis: "t".into(),
                    measured: "`J` = 1".into(),
                    holds: true,
                }],
                tables: vec![Table {
                    caption: "costs of `fig2`".into(),
                    header: vec!["`n`".into()],
                    rows: vec![vec!["`x`".into()]],
                }],
                ..Section::default()
            }],
            ..Report::default()
        };
        let h = render(&r);
        assert!(!h.contains('`'), "a literal backtick: {h}");
        assert!(h.contains("<code>impadm stability</code>"));
        assert!(
            !h.contains("<ol"),
            "the contents are numbered by the list and the titles"
        );
        assert_eq!(
            h.matches("1. Fixed duty cycles").count(),
            2,
            "contents and heading"
        );
    }
}
