//! The dataset's schema is the one declaration of every column: the part writer, the summary and
//! docs/conventions.md's tables agree with it, a renamed column is caught by all three, and a column
//! that is not there is an error that names it.

use crate::sweep::{manifest, run_into, tmpdir};
use polars::prelude::*;
use rpod_engine::dataset::Dataset;
use rpod_engine::schema::{self, Column, runs, summary};
use rpod_engine::sweep::Shard;

/// Every kind of column: circles and intercepts, dispersions, a budget, the burn lists.
const MANIFEST: &str = include_str!("../data/schema.toml");

fn conventions() -> String {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/conventions.md");
    std::fs::read_to_string(p).expect("docs/conventions.md")
}

/// A dataset of every kind of column, its runs and its summary.
fn dataset(name: &str) -> (Dataset, DataFrame, DataFrame) {
    let dir = tmpdir(name);
    run_into(&manifest(MANIFEST), &dir, 2, Shard::WHOLE, false);
    let ds = Dataset::new(&dir);
    let runs = ds.read_runs().unwrap();
    let summary = rpod_analysis::table::read_parquet(&ds.summary_path()).unwrap();
    (ds, runs, summary)
}

fn all_runs_columns() -> Vec<Column> {
    runs::ALL
        .iter()
        .chain(schema::burn_lists::ALL)
        .copied()
        .collect()
}

/// The summary's columns for a manifest without a stopping rule (no `converged`).
fn summary_columns() -> Vec<Column> {
    schema::summary_columns(Default::default())
        .into_iter()
        .filter(|c| *c != summary::CONVERGED)
        .collect()
}

#[test]
fn the_writer_the_summary_and_the_docs_follow_the_schema() {
    let (_, runs, summary) = dataset("schema-follow");
    assert_eq!(
        schema::check_frame(&all_runs_columns(), &runs),
        Vec::<String>::new()
    );
    let names: Vec<&str> = runs.get_column_names().iter().map(|n| n.as_str()).collect();
    let want: Vec<&str> = all_runs_columns().iter().map(|c| c.name).collect();
    assert_eq!(names, want, "the parts' columns in the schema's order");
    assert_eq!(
        schema::check_frame(&summary_columns(), &summary),
        Vec::<String>::new()
    );
    let names: Vec<&str> = summary
        .get_column_names()
        .iter()
        .map(|n| n.as_str())
        .collect();
    let want: Vec<&str> = summary_columns().iter().map(|c| c.name).collect();
    assert_eq!(names, want, "the summary's columns in the schema's order");
    let doc = schema::doc_mismatches(&conventions(), &schema::doc_tables());
    assert!(
        doc.is_empty(),
        "docs/conventions.md's column tables differ from the schema (`rpod schema --markdown` prints them):\n{}",
        doc.join("\n")
    );
}

#[test]
fn a_column_renamed_in_the_schema_alone_fails_the_writer_the_summary_and_the_docs_together() {
    let (_, runs, summary) = dataset("schema-rename");
    let rename = |cols: Vec<Column>| -> Vec<Column> {
        cols.into_iter()
            .map(|c| match c.name {
                "size_km" => Column {
                    name: "size_m",
                    ..c
                },
                _ => c,
            })
            .collect()
    };
    let (runs_cols, summary_cols) = (rename(all_runs_columns()), rename(summary_columns()));
    let writer = schema::check_frame(&runs_cols, &runs);
    assert!(
        writer.contains(&"no column `size_m`".to_string()),
        "{writer:?}"
    );
    assert!(
        writer
            .iter()
            .any(|w| w.contains("`size_km` the schema does not name"))
    );
    let summarized = schema::check_frame(&summary_cols, &summary);
    assert!(
        summarized.contains(&"no column `size_m`".to_string()),
        "{summarized:?}"
    );
    let tables: Vec<(&str, Vec<Column>)> = schema::doc_tables()
        .into_iter()
        .map(|(n, cols)| (n, rename(cols)))
        .collect();
    let doc = schema::doc_mismatches(&conventions(), &tables);
    assert!(
        doc.iter().filter(|d| d.contains("size_m")).count() == 2,
        "{doc:?}"
    );
}

#[test]
fn reading_a_column_that_is_not_there_is_an_error_that_names_it() {
    let (ds, runs, _) = dataset("schema-missing");
    let typo = Column {
        name: "dv_totl_mps",
        ..runs::DV_TOTAL_MPS
    };
    let e = typo.f64s(&runs, "the runs").unwrap_err().to_string();
    assert_eq!(e, "the runs has no column `dv_totl_mps`");
    assert_eq!(
        runs::DV_TOTAL_MPS.f64s(&runs, "the runs").unwrap().len(),
        80
    );
    let e = rpod_analysis::table::f64s(&runs, "size_kn")
        .unwrap_err()
        .to_string();
    assert!(e.contains("size_kn"), "{e}");
    drop(ds);
}
