//! Checks of frames and of the docs against the schema: which columns a frame lacks or holds
//! with another type, and the column tables of docs/conventions.md.

use super::*;

/// How `df` departs from `columns`: each column it lacks or holds with another type, then each it
/// holds that `columns` does not name. Empty when the frame is the schema's.
pub fn check_frame(columns: &[Column], df: &DataFrame) -> Vec<String> {
    let mut out = Vec::new();
    for c in columns {
        match df.column(c.name) {
            Err(_) => out.push(format!("no column `{}`", c.name)),
            Ok(col) => {
                let ok = match c.dtype {
                    DType::U64 => col.dtype() == &DataType::UInt64,
                    DType::U32 => col.dtype() == &DataType::UInt32,
                    DType::F64 => col.dtype() == &DataType::Float64,
                    DType::Text => col.dtype() == &DataType::String,
                    DType::Bool => col.dtype() == &DataType::Boolean,
                    DType::ListF64 => matches!(col.dtype(), DataType::List(_)),
                };
                if !ok {
                    out.push(format!(
                        "column `{}` is {}, not {}",
                        c.name,
                        col.dtype(),
                        c.dtype.name()
                    ));
                }
            }
        }
    }
    for name in df.get_column_names() {
        if !columns.iter().any(|c| c.name == name.as_str()) {
            out.push(format!("a column `{name}` the schema does not name"));
        }
    }
    out
}

/// A markdown table of `columns`: name, type, unit, meaning.
pub fn markdown_table(columns: &[Column]) -> String {
    let mut s = String::from("| column | type | unit | meaning |\n|---|---|---|---|\n");
    for c in columns {
        let unit = if c.unit.is_empty() { "" } else { c.unit };
        s.push_str(&format!(
            "| `{}` | {} | {} | {} |\n",
            c.name,
            c.dtype.name(),
            unit,
            c.meaning
        ));
    }
    s
}

/// Where `doc` (docs/conventions.md's text) differs from the schema: each table between the markers
/// `<!-- schema:NAME -->` and `<!-- /schema:NAME -->` against [`markdown_table`] of its columns.
/// Empty when they agree.
pub fn doc_mismatches(doc: &str, tables: &[(&str, Vec<Column>)]) -> Vec<String> {
    let mut out = Vec::new();
    for (name, columns) in tables {
        let (open, close) = (
            format!("<!-- schema:{name} -->"),
            format!("<!-- /schema:{name} -->"),
        );
        let Some(body) = doc
            .split_once(&open)
            .and_then(|(_, rest)| rest.split_once(&close))
            .map(|(b, _)| b.trim())
        else {
            out.push(format!("no table between {open} and {close}"));
            continue;
        };
        let want = markdown_table(columns);
        let (got, want) = (body.lines(), want.trim().lines());
        for (i, (g, w)) in got.clone().zip(want.clone()).enumerate() {
            if g.trim() != w.trim() {
                out.push(format!(
                    "table {name}, row {i}: the doc has `{g}`, the schema `{w}`"
                ));
            }
        }
        let (ng, nw) = (got.count(), want.count());
        if ng != nw {
            out.push(format!(
                "table {name}: the doc has {ng} lines, the schema {nw}"
            ));
        }
    }
    out
}

/// The tables docs/conventions.md holds, by marker name.
pub fn doc_tables() -> Vec<(&'static str, Vec<Column>)> {
    let safety_values: Vec<Column> = SAFETY_CELL_VALUES.iter().map(|v| v.column).collect();
    vec![
        ("runs", runs::ALL.to_vec()),
        ("burn-lists", burn_lists::ALL.to_vec()),
        ("summary", summary_columns(Groups::default())),
        ("budgets", BUDGET_COLUMNS.to_vec()),
        ("runs-safety", safety::ALL.to_vec()),
        ("burn-lists-safety", safety_lists::ALL.to_vec()),
        ("summary-safety", summary_safety::ALL.to_vec()),
        ("summary-safety-values", safety_values),
        ("runs-navigation", navigation::ALL.to_vec()),
        ("burn-lists-navigation", navigation_lists::ALL.to_vec()),
        (
            "summary-navigation-values",
            NAVIGATION_CELL_VALUES.iter().map(|v| v.column).collect(),
        ),
        ("runs-far", far::ALL.to_vec()),
        (
            "summary-far-values",
            FAR_CELL_VALUES.iter().map(|v| v.column).collect(),
        ),
    ]
}
