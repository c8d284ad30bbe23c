//! `coordinator study report DIR`: the analysis of a study run with
//! `coordinator serve --study DIR`.

use crate::output;
use crate::study::figure::{SusFigure, draw_sus_figure};
use crate::study::report::read_study;
use crate::study::sus::SUS_REFERENCE;
use clap::{Args, Subcommand};
use std::path::PathBuf;

#[derive(Debug, Clone, Args)]
pub struct StudyArgs {
    #[command(subcommand)]
    pub command: StudyCommand,
}

#[derive(Debug, Clone, Subcommand)]
pub enum StudyCommand {
    /// Per-item means and SDs, every participant's SUS score and its
    /// summary, formations and whether they converged; writes the figure.
    Report(ReportArgs),
}

#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// The directory given to `coordinator serve --study`.
    pub dir: PathBuf,
    /// Where to write the sorted-score figure (.png or .svg); default
    /// DIR/sus_scores.png.
    #[arg(long)]
    pub figure: Option<PathBuf>,
    /// Also write the report as JSON to FILE (`--json` alone or `--json -`:
    /// standard output).
    #[arg(long, value_name = "FILE", num_args = 0..=1, default_missing_value = "-")]
    pub json: Option<PathBuf>,
}

pub fn run(args: &StudyArgs) -> anyhow::Result<()> {
    let StudyCommand::Report(args) = &args.command;
    output::one_stdout(&[args.json.as_deref(), args.figure.as_deref()])?;
    // With `--json -` or `--figure -` standard output is the file.
    let to_stdout = output::any_stdout(&[args.json.as_deref(), args.figure.as_deref()]);
    let report = read_study(&args.dir)?;
    if to_stdout {
        eprint!("{}", report.to_text());
    } else {
        print!("{}", report.to_text());
    }
    if let Some(path) = &args.json {
        let json = serde_json::to_vec_pretty(&report).expect("the report serializes");
        output::write(path, "the study report", &json)?;
    }
    let scores = report.scores();
    if scores.is_empty() {
        eprintln!("no figure: nobody answered the questionnaire yet");
        return Ok(());
    }
    let path = args
        .figure
        .clone()
        .unwrap_or_else(|| args.dir.join("sus_scores.png"));
    let summary = report.sus.expect("scores exist, so a summary does");
    draw_sus_figure(
        &SusFigure {
            scores: &scores,
            reference: SUS_REFERENCE,
            title: format!(
                "SUS scores of {} participants: mean {:.2}, SD {:.2}, median {:.2}",
                summary.participants, summary.mean, summary.sd, summary.median
            ),
        },
        &path,
    )?;
    if to_stdout {
        eprintln!("Figure: {}", path.display());
    } else {
        println!("Figure: {}", path.display());
    }
    Ok(())
}
