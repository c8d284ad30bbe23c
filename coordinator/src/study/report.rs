//! `coordinator study report DIR`: reads what study mode stored (see
//! [`super::study`]) and reports what the paper reports: the per-item mean
//! and SD of the SUS answers (its Table I), each participant's SUS score,
//! their mean, SD, median and range, how many scored above 68, how many
//! formations each participant made and whether every one converged.

use super::store::participant_number;
use super::sus::{SUS_ITEMS, SUS_REFERENCE, SusError, SusSummary, mean_sd, summarize, sus_score};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why a study directory cannot be reported on.
#[derive(Debug, thiserror::Error)]
pub enum StudyReportError {
    #[error("{0} is not a directory: give the directory passed to `coordinator serve --study`")]
    NotADirectory(PathBuf),
    #[error("cannot read {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error(
        "{path} is not valid study data ({detail}): was it edited by hand? Restore it or remove it"
    )]
    BadFile { path: PathBuf, detail: String },
    #[error("the answers in {path} cannot be scored: {source}")]
    BadAnswers { path: PathBuf, source: SusError },
    #[error("{0}")]
    Input(#[from] swarm_msgs::input::ReadError),
    #[error(
        "{0} holds no participant who drew or answered (folders P01, P02, ...) yet: run a study with `coordinator serve --study` first"
    )]
    NoParticipants(PathBuf),
}

/// One participant's line of the report.
#[derive(Debug, Clone, Serialize)]
pub struct ParticipantRow {
    pub id: String,
    /// The ten answers, if the questionnaire was answered.
    pub answers: Option<Vec<u8>>,
    pub sus: Option<f64>,
    pub formations: usize,
    pub converged: usize,
    /// "drawing 2: superseded by a new drawing" for each formation that
    /// did not converge.
    pub not_converged: Vec<String>,
}

/// One SUS item across the participants who answered.
#[derive(Debug, Clone, Serialize)]
pub struct ItemRow {
    pub item: usize,
    pub mean: f64,
    pub sd: f64,
    pub statement: &'static str,
}

/// Everything `study report` prints.
#[derive(Debug, Clone, Serialize)]
pub struct StudyReport {
    pub dir: PathBuf,
    pub participants: Vec<ParticipantRow>,
    /// Empty when nobody answered.
    pub items: Vec<ItemRow>,
    pub sus: Option<SusSummary>,
    pub formations: usize,
    pub converged: usize,
    pub all_converged: bool,
    /// Formations whose realized shape was the mirror image.
    pub reflected: usize,
}

/// The largest study file read, bytes (a plan of 1024 targets is ~100 kB).
pub const MAX_STUDY_FILE_BYTES: u64 = 16 << 20;

/// What is at `path`, not following a link: None if nothing.
fn entry_kind(path: &Path) -> Result<Option<std::fs::FileType>, StudyReportError> {
    match std::fs::symlink_metadata(path) {
        Ok(m) => Ok(Some(m.file_type())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(source) => Err(StudyReportError::Read {
            path: path.into(),
            source,
        }),
    }
}

/// Reads a study file: never through a link (the server writes none), never
/// a device or FIFO, at most [`MAX_STUDY_FILE_BYTES`].
fn read_json(path: &Path) -> Result<serde_json::Value, StudyReportError> {
    if entry_kind(path)?.is_some_and(|k| k.is_symlink()) {
        return Err(bad(
            path,
            "it is a symbolic link; the server never writes one, so it is not read",
        ));
    }
    let bytes = swarm_msgs::input::read_bounded(path, MAX_STUDY_FILE_BYTES, "the study file")?;
    serde_json::from_slice(&bytes).map_err(|e| StudyReportError::BadFile {
        path: path.into(),
        detail: e.to_string(),
    })
}

fn bad(path: &Path, detail: &str) -> StudyReportError {
    StudyReportError::BadFile {
        path: path.into(),
        detail: detail.into(),
    }
}

/// The drawing number of `drawing-NN-plan.json`.
fn plan_number(name: &str) -> Option<u32> {
    name.strip_prefix("drawing-")?
        .strip_suffix("-plan.json")?
        .parse()
        .ok()
}

fn read_participant(id: String, dir: &Path) -> Result<(ParticipantRow, usize), StudyReportError> {
    let read_err = |source| StudyReportError::Read {
        path: dir.into(),
        source,
    };
    let mut drawings: Vec<u32> = std::fs::read_dir(dir)
        .map_err(read_err)?
        .flatten()
        .filter_map(|e| plan_number(&e.file_name().to_string_lossy()))
        .collect();
    drawings.sort_unstable();
    let mut converged = 0;
    let mut reflected = 0;
    let mut not_converged = Vec::new();
    for n in &drawings {
        let run = dir.join(format!("drawing-{n:02}-run.json"));
        if entry_kind(&run)?.is_none() {
            not_converged.push(format!(
                "drawing {n}: no run report (the server stopped before it ended)"
            ));
            continue;
        }
        let r = read_json(&run)?;
        let ok = r["converged"]
            .as_bool()
            .ok_or_else(|| bad(&run, "no \"converged\" field"))?;
        if r["reflected"].as_bool() == Some(true) {
            reflected += 1;
        }
        if ok {
            converged += 1;
        } else {
            let outcome = r["outcome"].as_str().unwrap_or("not converged");
            not_converged.push(format!("drawing {n}: {outcome}"));
        }
    }
    let sus_path = dir.join("sus.json");
    let (answers, sus) = if entry_kind(&sus_path)?.is_some() {
        let v = read_json(&sus_path)?;
        let answers: Vec<u8> = v["answers"]
            .as_array()
            .ok_or_else(|| bad(&sus_path, "no \"answers\" list"))?
            .iter()
            .map(|a| a.as_u64().and_then(|a| u8::try_from(a).ok()))
            .collect::<Option<_>>()
            .ok_or_else(|| bad(&sus_path, "answers must be whole numbers 1 to 5"))?;
        // Scored again from the answers: the stored score is not trusted.
        let score = sus_score(&answers).map_err(|source| StudyReportError::BadAnswers {
            path: sus_path.clone(),
            source,
        })?;
        (Some(answers), Some(score))
    } else {
        (None, None)
    };
    let row = ParticipantRow {
        id,
        answers,
        sus,
        formations: drawings.len(),
        converged,
        not_converged,
    };
    Ok((row, reflected))
}

/// Reads every participant directory (`P<digits>`) under `dir`.
pub fn read_study(dir: &Path) -> Result<StudyReport, StudyReportError> {
    if !dir.is_dir() {
        return Err(StudyReportError::NotADirectory(dir.into()));
    }
    let mut found: Vec<(u32, String)> = std::fs::read_dir(dir)
        .map_err(|source| StudyReportError::Read {
            path: dir.into(),
            source,
        })?
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let n = participant_number(&name)?;
            // The entry itself, not what a link points at: a participant
            // folder is one the server made inside DIR.
            match e.file_type() {
                Ok(t) if t.is_dir() => Some((n, name)),
                Ok(t) if t.is_symlink() => {
                    eprintln!(
                        "skipping {}: a symbolic link, not a participant folder the server made (study report reads nothing outside {})",
                        e.path().display(),
                        dir.display()
                    );
                    None
                }
                _ => None,
            }
        })
        .collect();
    if found.is_empty() {
        return Err(StudyReportError::NoParticipants(dir.into()));
    }
    found.sort();
    let mut participants = Vec::new();
    let mut reflected = 0;
    for (_, name) in found {
        let (row, r) = read_participant(name.clone(), &dir.join(&name))?;
        // A folder with no drawing and no answers (an older server made one
        // at Start) is nobody's participation: not counted.
        if row.formations == 0 && row.answers.is_none() {
            continue;
        }
        reflected += r;
        participants.push(row);
    }
    if participants.is_empty() {
        return Err(StudyReportError::NoParticipants(dir.into()));
    }
    let answered: Vec<&Vec<u8>> = participants
        .iter()
        .filter_map(|p| p.answers.as_ref())
        .collect();
    let items = if answered.is_empty() {
        Vec::new()
    } else {
        (0..10)
            .map(|k| {
                let v: Vec<f64> = answered.iter().map(|a| f64::from(a[k])).collect();
                let (mean, sd) = mean_sd(&v).expect("at least one answer");
                ItemRow {
                    item: k + 1,
                    mean,
                    sd,
                    statement: SUS_ITEMS[k],
                }
            })
            .collect()
    };
    let scores: Vec<f64> = participants.iter().filter_map(|p| p.sus).collect();
    let formations = participants.iter().map(|p| p.formations).sum();
    let converged = participants.iter().map(|p| p.converged).sum();
    Ok(StudyReport {
        dir: dir.into(),
        sus: summarize(&scores),
        items,
        formations,
        converged,
        all_converged: converged == formations,
        reflected,
        participants,
    })
}

impl StudyReport {
    /// The SUS scores, in participant order.
    pub fn scores(&self) -> Vec<f64> {
        self.participants.iter().filter_map(|p| p.sus).collect()
    }

    /// The report as the terminal shows it.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let answered = self.scores().len();
        let n = self.participants.len();
        let _ = writeln!(
            s,
            "Study in {}: {n} participant{}, {answered} answered the questionnaire\n",
            self.dir.display(),
            if n == 1 { "" } else { "s" }
        );
        if !self.items.is_empty() {
            let _ = writeln!(s, "SUS items (n = {answered})");
            let _ = writeln!(s, "item   mean     SD  statement");
            for r in &self.items {
                let _ = writeln!(
                    s,
                    "{:>4}  {:>5.2}  {:>5.2}  {}",
                    r.item, r.mean, r.sd, r.statement
                );
            }
            s.push('\n');
        }
        let _ = writeln!(s, "participant    SUS  formations  converged");
        for p in &self.participants {
            let sus = p.sus.map_or("-".to_string(), |v| format!("{v:.1}"));
            let _ = writeln!(
                s,
                "{:<11} {:>6}  {:>10}  {} of {}",
                p.id, sus, p.formations, p.converged, p.formations
            );
        }
        s.push('\n');
        match &self.sus {
            Some(m) => {
                let _ = writeln!(
                    s,
                    "SUS (n = {}): mean {:.2}, SD {:.2}, median {:.2}, range {:.1}-{:.1}; {} of {} above {SUS_REFERENCE:.0}",
                    m.participants,
                    m.mean,
                    m.sd,
                    m.median,
                    m.min,
                    m.max,
                    m.above_reference,
                    m.participants
                );
            }
            None => {
                let _ = writeln!(s, "SUS: nobody answered the questionnaire yet");
            }
        }
        let per = self.formations as f64 / self.participants.len() as f64;
        let _ = write!(
            s,
            "Formations: {} in all ({per:.1} per participant), {} converged, {} mirrored; ",
            self.formations, self.converged, self.reflected
        );
        if self.all_converged {
            let _ = writeln!(s, "every formation converged");
        } else {
            let _ = writeln!(s, "NOT every formation converged:");
            for p in &self.participants {
                for n in &p.not_converged {
                    let _ = writeln!(s, "  {} {n}", p.id);
                }
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("sketchswarm-report-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn write(path: PathBuf, v: serde_json::Value) {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, v.to_string()).unwrap();
    }

    #[test]
    fn a_small_study_is_summarised() {
        let d = temp("small");
        write(
            d.join("P01/sus.json"),
            serde_json::json!({"answers": [5,1,5,1,5,1,5,1,5,1], "sus": 0}),
        );
        write(d.join("P01/drawing-01-plan.json"), serde_json::json!({}));
        write(
            d.join("P01/drawing-01-run.json"),
            serde_json::json!({"converged": true, "reflected": false}),
        );
        write(d.join("P01/drawing-02-plan.json"), serde_json::json!({}));
        write(
            d.join("P01/drawing-02-run.json"),
            serde_json::json!({"converged": false, "outcome": "superseded by a new drawing"}),
        );
        write(
            d.join("P02/sus.json"),
            serde_json::json!({"answers": [3,3,3,3,3,3,3,3,3,3]}),
        );
        write(d.join("P02/drawing-01-plan.json"), serde_json::json!({}));
        std::fs::create_dir_all(d.join("notes")).unwrap();
        // Started and left without drawing: not a participant.
        std::fs::create_dir_all(d.join("P03")).unwrap();
        let r = read_study(&d).unwrap();
        assert_eq!(r.participants.len(), 2);
        assert!(
            r.to_text().contains(": 2 participants, 2 answered"),
            "{}",
            r.to_text()
        );
        // The stored score (0) is ignored: recomputed from the answers.
        assert_eq!(r.scores(), vec![100.0, 50.0]);
        let m = r.sus.unwrap();
        assert_eq!((m.mean, m.median, m.above_reference), (75.0, 75.0, 1));
        // Sample SD of 100 and 50: sqrt(2 * 25^2 / 1).
        assert!((m.sd - 50.0 / 2f64.sqrt()).abs() < 1e-9);
        assert_eq!(r.items[0].mean, 4.0);
        assert_eq!(r.items[1].mean, 2.0);
        assert_eq!((r.formations, r.converged, r.all_converged), (3, 1, false));
        let text = r.to_text();
        assert!(text.contains("SUS (n = 2): mean 75.00"), "{text}");
        assert!(
            text.contains("P01 drawing 2: superseded by a new drawing"),
            "{text}"
        );
        assert!(text.contains("P02 drawing 1: no run report"), "{text}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn links_out_of_dir_and_fifos_are_not_read() {
        let d = temp("hostile");
        let outside = temp("hostile-outside");
        write(
            outside.join("sus.json"),
            serde_json::json!({"answers": [5,1,5,1,5,1,5,1,5,1]}),
        );
        write(
            d.join("P01/sus.json"),
            serde_json::json!({"answers": [3,3,3,3,3,3,3,3,3,3]}),
        );
        // A participant folder that is a link to a folder outside DIR.
        std::os::unix::fs::symlink(&outside, d.join("P02")).unwrap();
        let r = read_study(&d).unwrap();
        assert_eq!(r.participants.len(), 1, "{:?}", r.participants);
        assert_eq!(r.scores(), vec![50.0]);
        // A FIFO where a run report should be: refused at once, no hang.
        write(d.join("P01/drawing-01-plan.json"), serde_json::json!({}));
        let fifo = d.join("P01/drawing-01-run.json");
        let c = std::ffi::CString::new(fifo.to_str().unwrap()).unwrap();
        // SAFETY: mkfifo(3) on a path in our own scratch directory.
        assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
        let started = std::time::Instant::now();
        let e = read_study(&d).unwrap_err().to_string();
        assert!(started.elapsed() < std::time::Duration::from_secs(2));
        assert!(
            e.contains("FIFO") && e.contains("drawing-01-run.json"),
            "{e}"
        );
        // A study file that is a link is not followed either.
        std::fs::remove_file(&fifo).unwrap();
        std::os::unix::fs::symlink(outside.join("sus.json"), &fifo).unwrap();
        let e = read_study(&d).unwrap_err().to_string();
        assert!(e.contains("symbolic link"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
        let _ = std::fs::remove_dir_all(&outside);
    }

    #[test]
    fn bad_directories_and_answers_are_explained() {
        let d = temp("bad");
        assert!(matches!(
            read_study(&d),
            Err(StudyReportError::NoParticipants(_))
        ));
        assert!(matches!(
            read_study(&d.join("missing")),
            Err(StudyReportError::NotADirectory(_))
        ));
        write(
            d.join("P01/sus.json"),
            serde_json::json!({"answers": [9,1,5,1,5,1,5,1,5,1]}),
        );
        assert!(matches!(
            read_study(&d),
            Err(StudyReportError::BadAnswers { .. })
        ));
        std::fs::write(d.join("P01/sus.json"), "{not json").unwrap();
        let e = read_study(&d).unwrap_err();
        assert!(e.to_string().contains("not valid study data"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }
}
