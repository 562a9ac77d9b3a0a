//! The list of analyses drives the report: each analysis chosen alone writes exactly
//! its own tables and figures (or says why a figure is left out), and `analysis.json`
//! names it and holds every analysis's entries; every column of its tables is
//! documented. Run on the format-version-1 fixture.

use std::collections::BTreeSet;
use std::path::PathBuf;

use analyze::analyses::ANALYSES;
use analyze::pipeline::{self, Analysis, FrameAccumulator, FramePlace};
use analyze::report::{ReportOptions, figures_not_drawn, write_report};
use analyze::table::TableFormat;
use analyze::{Analyses, AnalysisOptions, analyze_run};

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../data/fixtures/v1/ramp-tiny.mcap")
}

#[test]
fn each_analysis_alone_writes_its_own_tables_and_figures() {
    let dir = std::env::temp_dir().join(format!("analyze-analyses-{}", std::process::id()));
    let inputs = [fixture()];
    let report = ReportOptions {
        formats: &[TableFormat::Csv],
        ..ReportOptions::default()
    };
    for analysis in ANALYSES {
        let name = analysis.name();
        let options = AnalysisOptions {
            analyses: Analyses::NONE.with(name, true).unwrap(),
            ..AnalysisOptions::default()
        };
        let run = analyze_run(&inputs, &options, |_| {}).unwrap();
        let out = dir.join(name);
        write_report(&run, &inputs, &options, &report, &out).unwrap();
        let left_out = figures_not_drawn(&run, &options, &report);
        let tables = analysis.tables(&run, &options).unwrap();
        // Every column of its tables is documented, in order (docs/tables.md).
        for (table, df) in &tables {
            let documented = analyze::columns::TABLES
                .iter()
                .find(|t| t.0 == *table)
                .unwrap_or_else(|| panic!("{name}: table {table} is not in analyze::columns"));
            let columns: Vec<String> = df
                .get_column_names()
                .iter()
                .map(|c| c.to_string())
                .collect();
            let listed: Vec<&str> = documented.2.iter().map(|c| c.0).collect();
            assert_eq!(columns, listed, "{name}: {table}");
        }
        let mut expected: BTreeSet<String> = tables
            .iter()
            .flat_map(|(table, _)| [format!("{table}.csv"), format!("{table}.units.csv")])
            .collect();
        for figure in analysis.figures() {
            if !left_out.iter().any(|(f, _)| *f == figure.name) {
                expected.extend(["png", "svg"].map(|ext| format!("{}.{ext}", figure.name)));
            }
        }
        expected.insert("analysis.json".into());
        // The snapshot of the largest crystal comes with the per-frame analysis.
        if name == "frames" {
            expected.extend(["snapshot.png", "snapshot.svg"].map(String::from));
        }
        let files: BTreeSet<String> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(files, expected, "{name}");
        assert!(
            left_out
                .iter()
                .all(|(f, _)| analysis.figures().iter().any(|g| g.name == *f)),
            "{name}: {left_out:?}"
        );
        let record: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("analysis.json")).unwrap())
                .unwrap();
        assert_eq!(record["options"]["analyses"], serde_json::json!([name]));
        for key in ANALYSES.iter().flat_map(|a| a.record_keys()) {
            assert!(record.get(*key).is_some(), "{name}: {key}");
        }
        for (key, _) in analysis.record(&run, &options, &report) {
            assert!(analysis.record_keys().contains(&key), "{name}: {key}");
        }
        for a in ANALYSES {
            assert_eq!(
                record["options"].get(a.name()).is_some(),
                a.options_record(&options).is_some(),
                "{name}: the options of {}",
                a.name()
            );
        }
    }
    std::fs::remove_dir_all(dir).unwrap();
}

/// The results of a list of analyses defined outside the crate: one typed field.
#[derive(Debug, Clone, Default)]
struct Counted {
    frames: Option<usize>,
}

/// Counts the frames of the tables' selection.
struct Count;

impl Analysis<Counted> for Count {
    fn name(&self) -> &'static str {
        "count"
    }

    fn about(&self) -> &'static str {
        "Counts the frames"
    }

    fn accumulator(
        &self,
        _options: &pipeline::AnalysisOptions<Counted>,
    ) -> analyze::Result<Option<Box<dyn FrameAccumulator<Counted>>>> {
        Ok(Some(Box::new(Counter(0))))
    }

    fn table_docs(&self) -> Vec<analyze::columns::TableDoc> {
        Vec::new()
    }

    fn tables(
        &self,
        _run: &pipeline::RunAnalysis<Counted>,
        _options: &pipeline::AnalysisOptions<Counted>,
    ) -> analyze::Result<Vec<(&'static str, polars::prelude::DataFrame)>> {
        Ok(Vec::new())
    }
}

struct Counter(usize);

impl FrameAccumulator<Counted> for Counter {
    fn accumulate(&mut self, _: &analyze::AnalyzedFrame, _: &FramePlace) -> analyze::Result<()> {
        self.0 += 1;
        Ok(())
    }

    fn finish(self: Box<Self>, run: &mut pipeline::RunAnalysis<Counted>) -> analyze::Result<()> {
        run.results.frames = Some(self.0);
        Ok(())
    }
}

const COUNTING: &[&dyn Analysis<Counted>] = &[&Count];

#[test]
fn another_list_of_analyses_has_its_own_typed_results() {
    let defaults = AnalysisOptions::default();
    let options = pipeline::AnalysisOptions::<Counted> {
        phase: defaults.phase,
        profile: defaults.profile,
        lindemann: defaults.lindemann,
        selection: defaults.selection,
        every: defaults.every,
        from: defaults.from,
        to: defaults.to,
        analyses: pipeline::Analyses::all_of(COUNTING),
        timeline: defaults.timeline,
    };
    let run = analyze_run(&[fixture()], &options, |_| {}).unwrap();
    assert_eq!(run.results.frames, Some(run.rows.len()));
    let none = pipeline::AnalysisOptions {
        analyses: pipeline::Analyses::none_of(COUNTING),
        ..options
    };
    let run = analyze_run(&[fixture()], &none, |_| {}).unwrap();
    assert_eq!(run.results.frames, None);
    // The crate's list: each chosen analysis fills its own field, the others stay empty.
    let only = AnalysisOptions {
        analyses: Analyses::NONE.with("profile", true).unwrap(),
        ..defaults
    };
    let run = analyze_run(&[fixture()], &only, |_| {}).unwrap();
    let r = &run.results;
    assert!(r.profile.is_some() && r.lindemann.is_none() && r.frames.is_none());
}
