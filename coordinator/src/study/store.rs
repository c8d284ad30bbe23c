//! Study mode's storage (`serve --study DIR`): one directory per
//! participant, named by the server (`P01`, `P02`, ...), holding every
//! submission and the questionnaire answers:
//!
//! ```text
//! DIR/P01/drawing-01.png        the drawing as uploaded
//! DIR/P01/drawing-01-plan.json  its targets and the formation sent
//! DIR/P01/drawing-01-run.json   what became of it (converged, time, rotation)
//! DIR/P01/sus.json              the ten answers and the SUS score
//! ```
//!
//! A participant's directory is made at their first drawing (or answers),
//! not when Start is pressed: someone who starts and leaves without drawing
//! leaves nothing behind for `study report` to count.
//!
//! No personal data: no names, addresses or wall-clock times are stored.
//! The page only ever holds an opaque random token; the server maps it to
//! the participant, so nothing a client sends becomes part of a path.

use super::sus::sus_score;
use crate::output::{self, WriteError};
use rand::Rng;
use serde::Serialize;
use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Why the study directory cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error(
        "cannot use the study directory {path}: {source}. Give a directory you can write to (it is created if missing)"
    )]
    Dir {
        path: String,
        source: std::io::Error,
    },
    #[error(transparent)]
    Write(#[from] WriteError),
    #[error(transparent)]
    Answers(#[from] super::sus::SusError),
    #[error(
        "this participant already answered the questionnaire: press Next participant to start again"
    )]
    AlreadyAnswered,
}

/// One participant's place in the study.
#[derive(Debug)]
pub struct Participant {
    /// `P01`, `P02`, ...
    pub id: String,
    pub dir: PathBuf,
    /// Drawings stored so far.
    pub drawings: u32,
    pub answered: bool,
    started: Instant,
    /// Whether `dir` was made yet (at the first drawing or the answers).
    made: bool,
    /// The study's root and the ids this server has handed out (to pick a
    /// free number if another server took this one meanwhile).
    root: PathBuf,
    taken: Arc<Mutex<BTreeSet<u32>>>,
}

/// The files of one drawing.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DrawingFiles {
    pub number: u32,
    pub sketch: PathBuf,
    pub plan: PathBuf,
    pub run: PathBuf,
}

impl Participant {
    /// Makes the participant's directory if it is not made yet. If another
    /// server (or a hand-made folder) took the name meanwhile, the next free
    /// number is used and the participant renamed.
    fn make_dir(&mut self) -> Result<(), StudyError> {
        if self.made {
            return Ok(());
        }
        let dir_err = |source| StudyError::Dir {
            path: self.root.display().to_string(),
            source,
        };
        let mut number = participant_number(&self.id).unwrap_or(1);
        loop {
            let id = format!("P{number:02}");
            let dir = self.root.join(&id);
            match std::fs::create_dir(&dir) {
                Ok(()) => {
                    if id != self.id {
                        let mut taken = self.taken.lock().unwrap_or_else(|e| e.into_inner());
                        taken.insert(number);
                    }
                    self.id = id;
                    self.dir = dir;
                    self.made = true;
                    return Ok(());
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    number = next_free(
                        &self.root,
                        &self.taken.lock().unwrap_or_else(|e| e.into_inner()),
                    )
                    .map_err(dir_err)?
                    .max(number + 1);
                }
                Err(e) => return Err(dir_err(e)),
            }
        }
    }

    /// Where the next drawing goes.
    pub fn next_files(&self) -> DrawingFiles {
        let n = self.drawings + 1;
        DrawingFiles {
            number: n,
            sketch: self.dir.join(format!("drawing-{n:02}.png")),
            plan: self.dir.join(format!("drawing-{n:02}-plan.json")),
            run: self.dir.join(format!("drawing-{n:02}-run.json")),
        }
    }

    /// Stores an accepted drawing and its plan; returns its files.
    pub fn save_drawing(
        &mut self,
        sketch: &[u8],
        plan: &impl Serialize,
    ) -> Result<DrawingFiles, StudyError> {
        self.make_dir()?;
        let files = self.next_files();
        output::write(&files.sketch, "the drawing", sketch)?;
        let json = serde_json::json!({
            "participant": self.id,
            "drawing": files.number,
            "seconds_since_start": self.started.elapsed().as_secs_f64(),
            "plan": plan,
        });
        if let Err(e) = output::write(
            &files.plan,
            "the drawing's plan",
            &serde_json::to_vec_pretty(&json).expect("plans serialize"),
        ) {
            // No drawing without its plan (the report counts plans).
            let _ = std::fs::remove_file(&files.sketch);
            return Err(e.into());
        }
        self.drawings = files.number;
        Ok(files)
    }

    /// Scores and stores the ten answers (1..=5 each); returns the score.
    pub fn save_answers(&mut self, answers: &[u8]) -> Result<f64, StudyError> {
        if self.answered {
            return Err(StudyError::AlreadyAnswered);
        }
        let score = sus_score(answers)?;
        self.make_dir()?;
        let json = serde_json::json!({
            "participant": self.id,
            "answers": answers,
            "sus": score,
            "drawings": self.drawings,
        });
        output::write(
            &self.dir.join("sus.json"),
            "the questionnaire answers",
            &serde_json::to_vec_pretty(&json).expect("answers serialize"),
        )?;
        self.answered = true;
        Ok(score)
    }
}

/// The study directory and the participants of this server's life.
pub struct Study {
    pub root: PathBuf,
    by_token: Mutex<HashMap<String, Arc<tokio::sync::Mutex<Participant>>>>,
    /// Participant numbers handed out by this server (made or not yet).
    taken: Arc<Mutex<BTreeSet<u32>>>,
}

/// One past the highest participant number in `root` or in `taken`.
fn next_free(root: &Path, taken: &BTreeSet<u32>) -> std::io::Result<u32> {
    let on_disk = std::fs::read_dir(root)?
        .flatten()
        .filter_map(|e| participant_number(&e.file_name().to_string_lossy()))
        .max()
        .unwrap_or(0);
    Ok(on_disk.max(taken.last().copied().unwrap_or(0)) + 1)
}

/// A participant directory name: `P` and digits (what [`Study`] creates).
pub fn participant_number(name: &str) -> Option<u32> {
    let digits = name.strip_prefix('P')?;
    if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    digits.parse().ok()
}

/// Tokens are 32 lowercase hex digits.
fn is_token(s: &str) -> bool {
    s.len() == 32 && s.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f'))
}

impl Study {
    /// Opens (creating if needed) the study directory.
    pub fn open(root: &Path) -> Result<Self, StudyError> {
        let dir_err = |source| StudyError::Dir {
            path: root.display().to_string(),
            source,
        };
        std::fs::create_dir_all(root).map_err(dir_err)?;
        let root = root.canonicalize().map_err(dir_err)?;
        // Fail now, not at the first participant, if it is read-only (an
        // unnamed temporary file: nothing is left, no name is followed).
        tempfile::tempfile_in(&root).map_err(dir_err)?;
        Ok(Self {
            root,
            by_token: Mutex::new(HashMap::new()),
            taken: Arc::new(Mutex::new(BTreeSet::new())),
        })
    }

    /// Names the next participant (one past the highest `P<n>` already
    /// there or handed out) and returns `(token, participant id)`. Their
    /// directory is made at their first drawing or answers.
    pub fn start_participant(&self) -> Result<(String, String), StudyError> {
        let dir_err = |source| StudyError::Dir {
            path: self.root.display().to_string(),
            source,
        };
        let mut taken = self.taken.lock().unwrap_or_else(|e| e.into_inner());
        let next = next_free(&self.root, &taken).map_err(dir_err)?;
        taken.insert(next);
        drop(taken);
        let id = format!("P{next:02}");
        let dir = self.root.join(&id);
        let token = format!("{:032x}", rand::rng().random::<u128>());
        let participant = Participant {
            id: id.clone(),
            dir,
            drawings: 0,
            answered: false,
            started: Instant::now(),
            made: false,
            root: self.root.clone(),
            taken: Arc::clone(&self.taken),
        };
        self.by_token
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(
                token.clone(),
                Arc::new(tokio::sync::Mutex::new(participant)),
            );
        Ok((token, id))
    }

    /// The participant a page's token names, if this server issued it.
    pub fn participant(&self, token: &str) -> Option<Arc<tokio::sync::Mutex<Participant>>> {
        if !is_token(token) {
            return None;
        }
        self.by_token
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(token)
            .cloned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp(name: &str) -> PathBuf {
        let d =
            std::env::temp_dir().join(format!("sketchswarm-study-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn participants_are_numbered_by_the_server_and_found_by_token_only() {
        let root = temp("numbering");
        std::fs::create_dir_all(root.join("P07")).unwrap();
        std::fs::create_dir_all(root.join("notes")).unwrap();
        let study = Study::open(&root).unwrap();
        let (t1, id1) = study.start_participant().unwrap();
        let (t2, id2) = study.start_participant().unwrap();
        assert_eq!((id1.as_str(), id2.as_str()), ("P08", "P09"));
        // Nothing is made until a participant draws.
        assert!(!root.join("P08").exists() && !root.join("P09").exists());
        assert_ne!(t1, t2);
        assert!(study.participant(&t1).is_some());
        for bad in ["../P08", "P08", "", &t1.to_uppercase(), &"0".repeat(32)] {
            assert!(study.participant(bad).is_none(), "{bad}");
        }
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn drawings_and_answers_land_in_the_participants_directory() {
        let root = temp("files");
        let study = Study::open(&root).unwrap();
        let (token, _) = study.start_participant().unwrap();
        let p = study.participant(&token).unwrap();
        let mut p = p.blocking_lock();
        let files = p
            .save_drawing(b"png bytes", &serde_json::json!({"targets": []}))
            .unwrap();
        assert_eq!(files.number, 1);
        assert!(files.sketch.ends_with("P01/drawing-01.png"));
        assert_eq!(std::fs::read(&files.sketch).unwrap(), b"png bytes");
        assert!(p.next_files().run.ends_with("P01/drawing-02-run.json"));
        assert!(p.save_answers(&[3; 9]).is_err());
        assert_eq!(
            p.save_answers(&[5, 1, 5, 1, 5, 1, 5, 1, 5, 1]).unwrap(),
            100.0
        );
        assert!(matches!(
            p.save_answers(&[3; 10]),
            Err(StudyError::AlreadyAnswered)
        ));
        let saved: serde_json::Value =
            serde_json::from_slice(&std::fs::read(p.dir.join("sus.json")).unwrap()).unwrap();
        assert_eq!(saved["sus"], 100.0);
        assert_eq!(saved["drawings"], 1);
        let _ = std::fs::remove_dir_all(&root);
    }

    #[test]
    fn answers_on_a_full_disk_fail_with_the_file_named_and_leave_nothing() {
        let disk = crate::output::full_disk::FullDisk::mount("study");
        let study = Study::open(disk.path()).unwrap();
        let (token, id) = study.start_participant().unwrap();
        let p = study.participant(&token).unwrap();
        let mut p = p.blocking_lock();
        disk.fill();
        let big = vec![7u8; 128 << 10];
        let e = p
            .save_drawing(&big, &serde_json::json!({"targets": []}))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("drawing-01.png") && e.contains("the disk is full"),
            "{e}"
        );
        let e = p
            .save_answers(&[5, 1, 5, 1, 5, 1, 5, 1, 5, 1])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sus.json") && e.contains("the disk is full"),
            "{e}"
        );
        assert!(!p.answered);
        // The directory may or may not have been made on the full disk;
        // nothing is left in it either way.
        let left: Vec<_> = std::fs::read_dir(disk.path().join(&id))
            .map(|d| d.collect())
            .unwrap_or_default();
        assert!(left.is_empty(), "left behind: {left:?}");
    }

    #[test]
    fn directory_names() {
        assert_eq!(participant_number("P01"), Some(1));
        assert_eq!(participant_number("P120"), Some(120));
        for bad in ["P", "p01", "P0x", "P-1", "Q01", "P01/.."] {
            assert_eq!(participant_number(bad), None, "{bad}");
        }
    }

    #[test]
    fn the_folder_is_made_at_the_first_drawing_under_a_free_name() {
        let root = temp("lazy");
        let study = Study::open(&root).unwrap();
        let (_, empty) = study.start_participant().unwrap();
        let (token, id) = study.start_participant().unwrap();
        assert_eq!((empty.as_str(), id.as_str()), ("P01", "P02"));
        // Another server made P02 meanwhile: the drawing goes to P03.
        std::fs::create_dir(root.join("P02")).unwrap();
        let p = study.participant(&token).unwrap();
        let mut p = p.blocking_lock();
        let files = p.save_drawing(b"png", &serde_json::json!({})).unwrap();
        assert_eq!(p.id, "P03");
        assert!(files.sketch.ends_with("P03/drawing-01.png"), "{files:?}");
        assert!(!root.join("P01").exists(), "the participant who never drew");
        assert!(
            std::fs::read_dir(root.join("P02"))
                .unwrap()
                .next()
                .is_none()
        );
        // The next participant skips every number handed out.
        drop(p);
        assert_eq!(study.start_participant().unwrap().1, "P04");
        let _ = std::fs::remove_dir_all(&root);
    }
}
