//! The page's pieces: escaped text, frames as JSON tables the page's script pages, sorts and
//! filters, and the page around them.

use crate::error::Result;
use polars::prelude::*;
use rpod_engine::schema::Column as SchemaColumn;
use std::fmt::Write;

/// `s` as HTML text.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            c => o.push(c),
        }
    }
    o
}

/// `s` as a JSON string, safe inside a `<script>` element.
pub fn json_str(s: &str) -> String {
    let mut o = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => o.push_str("\\\""),
            '\\' => o.push_str("\\\\"),
            '<' => o.push_str("\\u003c"),
            c if (c as u32) < 0x20 => {
                let _ = write!(o, "\\u{:04x}", c as u32);
            }
            c => o.push(c),
        }
    }
    o.push('"');
    o
}

/// A number as JSON: the shortest text that reads back as the same f64 (null where not finite).
fn json_num(x: f64) -> String {
    if x.is_finite() {
        format!("{x:?}")
    } else {
        "null".into()
    }
}

fn json_value(v: AnyValue<'_>) -> String {
    match v {
        AnyValue::Null => "null".into(),
        AnyValue::Boolean(b) => b.to_string(),
        AnyValue::String(s) => json_str(s),
        AnyValue::StringOwned(s) => json_str(&s),
        AnyValue::Float64(x) => json_num(x),
        AnyValue::Float32(x) => json_num(x as f64),
        AnyValue::Int8(x) => x.to_string(),
        AnyValue::Int16(x) => x.to_string(),
        AnyValue::Int32(x) => x.to_string(),
        AnyValue::Int64(x) => x.to_string(),
        AnyValue::UInt8(x) => x.to_string(),
        AnyValue::UInt16(x) => x.to_string(),
        AnyValue::UInt32(x) => x.to_string(),
        AnyValue::UInt64(x) => x.to_string(),
        // Lists in full (polars' own text shows three items).
        AnyValue::List(s) => {
            let items: Vec<String> = s.iter().map(json_value).collect();
            format!("[{}]", items.join(","))
        }
        other => json_str(&other.to_string()),
    }
}

/// How a table is shown: which columns at first, which filter as choices and which as a range.
#[derive(Default)]
pub struct TableView<'a> {
    /// The columns shown before "every column" is ticked (all where empty).
    pub shown: Vec<&'a str>,
    /// Columns filtered by a choice of their values.
    pub choices: Vec<&'a str>,
    /// A column filtered by a range.
    pub range: Option<&'a str>,
    /// Rows marked, by row index, with what to say of each.
    pub marked: Vec<(usize, String)>,
}

/// `df` as a table the page's script draws: every value in full (in the JSON), labels, units and
/// meanings from the schema where it declares the column.
pub fn table(
    id: &str,
    df: &DataFrame,
    view: &TableView<'_>,
    schema: &[SchemaColumn],
) -> Result<String> {
    let mut j = String::from("{\"columns\":[");
    for (k, c) in df.columns().iter().enumerate() {
        let name = c.name().as_str();
        let decl = schema.iter().find(|s| s.name == name);
        let _ = write!(
            j,
            "{}{{\"name\":{},\"unit\":{},\"meaning\":{},\"shown\":{}}}",
            if k > 0 { "," } else { "" },
            json_str(name),
            json_str(decl.map_or("", |d| d.unit)),
            json_str(decl.map_or("", |d| d.meaning)),
            view.shown.is_empty() || view.shown.contains(&name)
        );
    }
    j.push_str("],\"rows\":[");
    let cols: Vec<&Column> = df.columns().iter().collect();
    for i in 0..df.height() {
        j.push_str(if i > 0 { ",[" } else { "[" });
        for (k, c) in cols.iter().enumerate() {
            if k > 0 {
                j.push(',');
            }
            j.push_str(&json_value(c.get(i)?));
        }
        j.push(']');
    }
    j.push_str("],\"choices\":[");
    j.push_str(
        &view
            .choices
            .iter()
            .filter(|c| df.column(c).is_ok())
            .map(|c| json_str(c))
            .collect::<Vec<_>>()
            .join(","),
    );
    j.push_str("],\"range\":");
    j.push_str(
        &view
            .range
            .filter(|c| df.column(c).is_ok())
            .map_or("null".into(), json_str),
    );
    j.push_str(",\"marked\":{");
    j.push_str(
        &view
            .marked
            .iter()
            .map(|(i, why)| format!("\"{i}\":{}", json_str(why)))
            .collect::<Vec<_>>()
            .join(","),
    );
    j.push_str("}}");
    Ok(format!(
        "<div class=\"rt\" id=\"{id}\"></div>\n<script type=\"application/json\" id=\"{id}-data\">{j}</script>\n"
    ))
}

/// The page: a title, the sections' HTML, the style and the script, nothing fetched.
pub fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src 'unsafe-inline'; \
         script-src 'unsafe-inline'; img-src data:\">\n<title>{}</title>\n<style>\n{}</style>\n</head>\n\
         <body>\n{body}<script>\n{}</script>\n</body>\n</html>\n",
        esc(title),
        include_str!("report.css"),
        include_str!("report.js")
    )
}
