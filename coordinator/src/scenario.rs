//! Scenario files (`coordinator run --scenario exp.toml`): one TOML file
//! that fixes an experiment (the sketch, the swarm, the planner's and the
//! run's options, the gains) and a fault schedule applied at simulated
//! times. docs/scenario.md lists every key.
//!
//! Every key is optional but `sketch` (or `text`, or a storyboard's
//! `sketches` or `texts`); a key left out takes the command
//! line's default, and a flag given on the command line overrides the
//! file. Unknown keys and bad values are refused while the file is read,
//! with the line they are on. The resolved scenario (every value in force,
//! paths absolute) is what the report and the recording embed, and what
//! `coordinator run --again REPORT.json` repeats.

use crate::cli::run_cmd::{ModeArg, RunOptions};
use crate::cli::sketch_args::SketchArgs;
use crate::runtime::schedule::ScheduledFault;
use anyhow::Context;
use clap::ValueEnum;
use planner::formation::FormationParams;
use planner::graph::GraphKind;
use planner::targets::TargetMode;
use serde::{Deserialize, Deserializer, Serialize, de::Error as _};
use std::path::{Path, PathBuf};
use swarm_msgs::Law;

/// Largest scenario file read, bytes.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// A scenario as written (every key optional) or resolved (every key set).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The sketch image (PNG or JPEG), relative to the scenario file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sketch: Option<PathBuf>,
    /// Typed text instead of a sketch (`--text`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
    /// A storyboard: the frames' sketches in order, relative to the
    /// scenario file (instead of `sketch`; docs/storyboard.md).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sketches: Vec<PathBuf>,
    /// A storyboard of typed texts, one a frame.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub texts: Vec<String>,
    /// Play the storyboard again and again until `max_sim_time` (`--loop`).
    #[serde(rename = "loop", skip_serializing_if = "Option::is_none")]
    pub looping: Option<bool>,
    #[serde(
        default,
        deserialize_with = "robots",
        skip_serializing_if = "Option::is_none"
    )]
    pub robots: Option<usize>,
    /// Width and height, metres.
    #[serde(
        default,
        deserialize_with = "arena",
        skip_serializing_if = "Option::is_none"
    )]
    pub arena: Option<[f64; 2]>,
    #[serde(
        default,
        deserialize_with = "positive",
        skip_serializing_if = "Option::is_none"
    )]
    pub d_min: Option<f64>,
    /// corners or strokes.
    #[serde(
        default,
        deserialize_with = "choice::<_, TargetMode>",
        skip_serializing_if = "Option::is_none"
    )]
    pub targets: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub upright: Option<bool>,
    /// The edge detector's Gaussian scale, pixels.
    #[serde(
        default,
        deserialize_with = "positive_f32",
        skip_serializing_if = "Option::is_none"
    )]
    pub sigma: Option<f32>,
    #[serde(
        default,
        deserialize_with = "choice::<_, GraphKind>",
        skip_serializing_if = "Option::is_none"
    )]
    pub graph: Option<String>,
    /// The planner's method: guarded or paper.
    #[serde(
        default,
        deserialize_with = "choice::<_, Law>",
        skip_serializing_if = "Option::is_none"
    )]
    pub law: Option<String>,
    /// Every agent's law (`--agent-law`).
    #[serde(
        default,
        deserialize_with = "agent_law",
        skip_serializing_if = "Option::is_none"
    )]
    pub agent_law: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Initial poses (CSV), relative to the scenario file; instead of the seed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial: Option<PathBuf>,
    #[serde(
        default,
        deserialize_with = "choice::<_, ModeArg>",
        skip_serializing_if = "Option::is_none"
    )]
    pub mode: Option<String>,
    /// Simulated seconds every edge must hold.
    #[serde(
        default,
        deserialize_with = "seconds_or_zero",
        skip_serializing_if = "Option::is_none"
    )]
    pub hold: Option<f64>,
    #[serde(
        default,
        deserialize_with = "seconds",
        skip_serializing_if = "Option::is_none"
    )]
    pub max_sim_time: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub respawn: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gains: Option<Gains>,
    /// Outputs, relative to the scenario file (never repeated by --again).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub record: Option<PathBuf>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub report: Option<PathBuf>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub figure: Option<PathBuf>,
    /// Once formed, travel along this path (`--path`, docs/path.md): a
    /// drawing of one stroke or a CSV of waypoints, relative to the
    /// scenario file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub path: Option<PathBuf>,
    /// How fast the shape travels along the path, m/s (`--speed`).
    #[serde(
        default,
        deserialize_with = "speed",
        skip_serializing_if = "Option::is_none"
    )]
    pub speed: Option<f64>,
    /// Turn the shape with the path's direction (`--turn-with-path`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub turn_with_path: Option<bool>,
    /// The fault schedule, `[[fault]]` tables.
    #[serde(default, rename = "fault", skip_serializing_if = "Vec::is_empty")]
    pub faults: Vec<Fault>,
}

/// The formation law's gains (`FormationParams`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gains {
    /// k of the paper's distance law.
    #[serde(
        default,
        deserialize_with = "non_negative",
        skip_serializing_if = "Option::is_none"
    )]
    pub paper: Option<f64>,
    /// k of the guarded law's distance term.
    #[serde(
        default,
        deserialize_with = "non_negative",
        skip_serializing_if = "Option::is_none"
    )]
    pub guarded: Option<f64>,
    /// k_d of the displacement and target terms, 1/s.
    #[serde(
        default,
        deserialize_with = "non_negative",
        skip_serializing_if = "Option::is_none"
    )]
    pub displacement: Option<f64>,
    /// Speed cap of the single-integrator velocity, m/s.
    #[serde(
        default,
        deserialize_with = "positive",
        skip_serializing_if = "Option::is_none"
    )]
    pub max_speed: Option<f64>,
}

/// One `[[fault]]`: at simulated time `at`, kill these robots' agents
/// (SIGKILL) and start these again; or crash the sim (`kill_sim`) or the
/// coordinator itself (`kill_coordinator`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fault {
    /// Simulated seconds.
    #[serde(deserialize_with = "at")]
    pub at: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub kill: Vec<usize>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub respawn: Vec<usize>,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub kill_sim: bool,
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub kill_coordinator: bool,
}

fn number<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    // TOML integers (`hold = 2`) are numbers too.
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum N {
        F(f64),
        I(i64),
    }
    match N::deserialize(d) {
        Ok(N::F(v)) => Ok(v),
        Ok(N::I(v)) => Ok(v as f64),
        Err(_) => Err(D::Error::custom("expected a number")),
    }
}

fn checked<'de, D: Deserializer<'de>>(
    d: D,
    check: fn(&str) -> Result<f64, String>,
) -> Result<Option<f64>, D::Error> {
    let v = number(d)?;
    check(&v.to_string()).map(Some).map_err(D::Error::custom)
}

fn seconds<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    checked(d, crate::cli::values::seconds)
}

fn seconds_or_zero<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    checked(d, crate::cli::values::seconds_or_zero)
}

fn non_negative<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    checked(d, crate::cli::values::non_negative)
}

fn positive<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = number(d)?;
    if v.is_finite() && v > 0.0 {
        Ok(Some(v))
    } else {
        Err(D::Error::custom(format!(
            "{v} is not usable: give a positive number"
        )))
    }
}

fn speed<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    let v = number(d)?;
    crate::cli::path_args::check_speed(v)
        .map(|()| Some(v))
        .map_err(|e| D::Error::custom(format!("speed = {e}")))
}

fn positive_f32<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f32>, D::Error> {
    positive(d).map(|v| v.map(|v| v as f32))
}

fn at<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    let v = number(d)?;
    if v.is_finite() && (0.0..=crate::cli::values::MAX_SECONDS).contains(&v) {
        Ok(v)
    } else {
        Err(D::Error::custom(format!(
            "at = {v} is not usable: give the simulated time of the fault in seconds, 0 or more"
        )))
    }
}

fn robots<'de, D: Deserializer<'de>>(d: D) -> Result<Option<usize>, D::Error> {
    let v = i64::deserialize(d)?;
    let max = swarm_msgs::limits::MAX_ROBOTS as i64;
    if (1..=max).contains(&v) {
        Ok(Some(v as usize))
    } else {
        Err(D::Error::custom(format!(
            "robots = {v} is not usable: give 1 to {max}"
        )))
    }
}

fn arena<'de, D: Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    let v = <[f64; 2]>::deserialize(d)
        .map_err(|_| D::Error::custom("give the arena as [width, height] in metres"))?;
    if v.iter().all(|x| x.is_finite() && *x > 0.0) {
        Ok(Some(v))
    } else {
        Err(D::Error::custom(format!(
            "arena = {v:?} is not usable: give a positive width and height in metres"
        )))
    }
}

/// A string naming one of `T`'s values, as its flag spells them.
fn choice<'de, D: Deserializer<'de>, T: ValueEnum>(d: D) -> Result<Option<String>, D::Error> {
    let s = String::deserialize(d)?;
    match T::from_str(&s, false) {
        Ok(_) => Ok(Some(s)),
        Err(_) => {
            let names: Vec<String> = T::value_variants()
                .iter()
                .filter_map(|v| v.to_possible_value().map(|p| p.get_name().to_string()))
                .collect();
            Err(D::Error::custom(format!(
                "{s:?} is not one of: {}",
                names.join(", ")
            )))
        }
    }
}

fn agent_law<'de, D: Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    let s = String::deserialize(d)?;
    agent::laws::known_name(&s)
        .map(Some)
        .map_err(D::Error::custom)
}

/// The 1-based line of the first `key = ...` at the start of a line.
fn line_of(text: &str, key: &str) -> Option<usize> {
    text.lines()
        .position(|l| {
            l.trim_start()
                .strip_prefix(key)
                .is_some_and(|rest| rest.trim_start().starts_with('='))
        })
        .map(|i| i + 1)
}

/// A scenario file read and checked, its relative paths made absolute.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub scenario: Scenario,
    /// Where it came from (for messages).
    pub origin: String,
}

impl Scenario {
    /// Parses a TOML scenario; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> anyhow::Result<Self> {
        toml::from_str(text).map_err(|e| {
            anyhow::anyhow!(
                "in the scenario {origin}: {}\n(docs/scenario.md lists every key and its values)",
                e.to_string().trim_end()
            )
        })
    }

    /// Reads the scenario file `path`: parsed, and its `sketch` and
    /// `initial` (and outputs) taken relative to the file's directory.
    pub fn read(path: &Path) -> anyhow::Result<Loaded> {
        let bytes = swarm_msgs::input::read_bounded(path, MAX_SCENARIO_BYTES, "the scenario")?;
        let text = String::from_utf8(bytes)
            .map_err(|_| anyhow::anyhow!("the scenario {} is not UTF-8 text", path.display()))?;
        let origin = path.display().to_string();
        let mut scenario = Self::from_toml(&text, &origin)?;
        let drawings = [
            scenario.sketch.is_some(),
            scenario.text.is_some(),
            !scenario.sketches.is_empty(),
            !scenario.texts.is_empty(),
        ];
        anyhow::ensure!(
            drawings.iter().filter(|d| **d).count() <= 1,
            "in the scenario {origin}: more than one of sketch, text, sketches and texts is given: keep one of them"
        );
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let dir = if dir.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            dir
        };
        let dir = std::path::absolute(&dir).unwrap_or(dir);
        let at_line =
            |key: &str| line_of(&text, key).map_or(String::new(), |l| format!(" (line {l})"));
        let how = [
            ("speed", scenario.speed.is_some()),
            ("turn_with_path", scenario.turn_with_path.is_some()),
        ];
        if let Some((key, _)) = how.iter().find(|(_, set)| *set && scenario.path.is_none()) {
            anyhow::bail!(
                "in the scenario {origin}: {key}{} says how the shape travels along a path, but no \
                 path is given: add path = \"PATH.csv\" (or a drawing of one stroke, relative to \
                 the scenario file) or leave {key} out",
                at_line(key)
            );
        }
        for (key, p) in [
            ("sketch", &mut scenario.sketch),
            ("initial", &mut scenario.initial),
            ("path", &mut scenario.path),
        ] {
            if let Some(rel) = p.take() {
                let abs = dir.join(&rel);
                anyhow::ensure!(
                    abs.is_file(),
                    "in the scenario {origin}: {key} = {:?}{}: there is no file {}; paths are \
                     relative to the scenario file's directory: fix the path or put the file there",
                    rel.display().to_string(),
                    at_line(key),
                    abs.display()
                );
                *p = Some(abs.canonicalize().unwrap_or(abs));
            }
        }
        for (k, rel) in scenario.sketches.iter_mut().enumerate() {
            let abs = dir.join(&*rel);
            anyhow::ensure!(
                abs.is_file(),
                "in the scenario {origin}: sketches[{k}] = {:?}{}: there is no file {}; paths are \
                 relative to the scenario file's directory: fix the path or put the file there",
                rel.display().to_string(),
                at_line("sketches"),
                abs.display()
            );
            *rel = abs.canonicalize().unwrap_or(abs);
        }
        for p in [
            &mut scenario.record,
            &mut scenario.report,
            &mut scenario.figure,
        ] {
            if let Some(rel) = p.take() {
                *p = Some(if rel.as_os_str() == "-" {
                    rel
                } else {
                    dir.join(rel)
                });
            }
        }
        Ok(Loaded { scenario, origin })
    }

    /// The scenario embedded in a report (`scenario`), for `--again`.
    pub fn from_report(value: &serde_json::Value, origin: &str) -> anyhow::Result<Self> {
        Self::deserialize(value).map_err(|e| {
            anyhow::anyhow!("the scenario embedded in the report {origin} is not usable: {e}")
        })
    }

    /// Sets every option of `sketch` and `run` the scenario gives, except
    /// those `given` on the command line (which override the file). Gains
    /// are applied in [`Scenario::formation_params`].
    pub fn apply(
        &self,
        sketch: &mut SketchArgs,
        run: &mut RunOptions,
        given: impl Fn(&str) -> bool,
    ) {
        let e = |s: &Option<String>| s.as_deref().map(|s| s.to_string());
        // The drawing: a file or a text, whichever the command line gives
        // wins over both of the file's.
        if !given("sketch") && !given("text") {
            let one = |v: &Option<PathBuf>| v.clone().map(|p| vec![p]);
            set(&mut sketch.sketches, given("sketch"), one(&self.sketch));
            set(
                &mut sketch.texts,
                given("text"),
                self.text.clone().map(|t| vec![t]),
            );
            let listed = |v: &[PathBuf]| (!v.is_empty()).then(|| v.to_vec());
            set(
                &mut sketch.sketches,
                given("sketch"),
                listed(&self.sketches),
            );
            set(
                &mut sketch.texts,
                given("text"),
                (!self.texts.is_empty()).then(|| self.texts.clone()),
            );
        }
        set(&mut sketch.robots, given("robots"), self.robots);
        set(
            &mut sketch.arena.size,
            given("size"),
            self.arena.map(|a| a.to_vec()),
        );
        set(&mut sketch.d_min, given("d_min"), self.d_min);
        set(
            &mut sketch.targets,
            given("targets"),
            e(&self.targets).and_then(|s| TargetMode::from_str(&s, false).ok()),
        );
        set(&mut sketch.upright, given("upright"), self.upright);
        set(&mut sketch.sigma, given("sigma"), self.sigma.map(Some));
        set(
            &mut sketch.graph,
            given("graph"),
            e(&self.graph).and_then(|s| GraphKind::from_str(&s, false).ok()),
        );
        set(
            &mut sketch.law,
            given("law"),
            e(&self.law).and_then(|s| Law::from_str(&s, false).ok()),
        );
        set(
            &mut run.agents.agent_law,
            given("agent_law"),
            self.agent_law.clone().map(Some),
        );
        set(&mut run.seed, given("seed"), self.seed);
        set(
            &mut run.initial,
            given("initial"),
            self.initial.clone().map(Some),
        );
        set(
            &mut run.mode,
            given("mode"),
            e(&self.mode).and_then(|s| ModeArg::from_str(&s, false).ok()),
        );
        set(&mut run.hold, given("hold"), self.hold);
        set(&mut run.looping, given("loop"), self.looping);
        set(
            &mut run.max_sim_time,
            given("max_sim_time"),
            self.max_sim_time,
        );
        set(&mut run.respawn, given("respawn"), self.respawn);
        set(
            &mut run.travel.path,
            given("path"),
            self.path.clone().map(Some),
        );
        set(&mut run.travel.speed, given("speed"), self.speed.map(Some));
        set(
            &mut run.travel.turn_with_path,
            given("turn_with_path"),
            self.turn_with_path,
        );
        set(
            &mut run.record,
            given("record"),
            self.record.clone().map(Some),
        );
        set(
            &mut run.report,
            given("report"),
            self.report.clone().map(Some),
        );
        set(
            &mut run.figure,
            given("figure"),
            self.figure.clone().map(Some),
        );
    }

    /// The planner's parameters of `sketch`, with this scenario's gains.
    pub fn formation_params(&self, sketch: &SketchArgs) -> anyhow::Result<FormationParams> {
        let mut p = sketch.formation_params()?;
        if let Some(g) = &self.gains {
            p.gain = g.paper.unwrap_or(p.gain);
            p.guarded_gain = g.guarded.unwrap_or(p.guarded_gain);
            p.displacement_gain = g.displacement.unwrap_or(p.displacement_gain);
            p.max_speed = g.max_speed.unwrap_or(p.max_speed);
        }
        Ok(p)
    }

    /// Checks the fault schedule against the swarm (and warns about an
    /// entry past the time limit).
    pub fn check_faults(&self, robots: usize, max_sim_time: f64) -> anyhow::Result<()> {
        for (i, f) in self.faults.iter().enumerate() {
            let which = format!("[[fault]] number {} (at = {})", i + 1, f.at);
            for (key, list) in [("kill", &f.kill), ("respawn", &f.respawn)] {
                if let Some(k) = list.iter().find(|&&k| k >= robots) {
                    anyhow::bail!(
                        "{which}: {key} = [{k}]: the swarm has robots 0 to {}; give ids below robots = {robots}",
                        robots - 1
                    );
                }
            }
            anyhow::ensure!(
                !f.kill.is_empty() || !f.respawn.is_empty() || f.kill_sim || f.kill_coordinator,
                "{which} kills and restarts nobody: give kill = [ids], respawn = [ids], kill_sim = true or kill_coordinator = true"
            );
            if f.at >= max_sim_time {
                eprintln!(
                    "warning: {which} is never reached: the run stops at max_sim_time = {max_sim_time} s"
                );
            }
        }
        Ok(())
    }

    /// The schedule as the runtime applies it.
    pub fn schedule(&self) -> Vec<ScheduledFault> {
        self.faults
            .iter()
            .map(|f| ScheduledFault {
                at_s: f.at,
                kill: f.kill.clone(),
                respawn: f.respawn.clone(),
                kill_sim: f.kill_sim,
                kill_coordinator: f.kill_coordinator,
            })
            .collect()
    }

    /// The resolved scenario of a run made with `sketch`, `run` and
    /// `params`, and this scenario's faults: every value in force, the
    /// sketch and initial poses by absolute path.
    pub fn resolved(
        &self,
        sketch: &SketchArgs,
        run: &RunOptions,
        params: &FormationParams,
    ) -> Scenario {
        let abs = |p: &Path| {
            std::path::absolute(p)
                .ok()
                .and_then(|a| a.canonicalize().ok().or(Some(a)))
                .unwrap_or_else(|| p.to_path_buf())
        };
        let name = |v: Option<clap::builder::PossibleValue>| v.map(|p| p.get_name().to_string());
        let storyboard = sketch.frame_count() > 1;
        Scenario {
            sketch: (!storyboard && sketch.texts.is_empty())
                .then(|| sketch.sketches.first().map(|p| abs(p)))
                .flatten(),
            text: (!storyboard)
                .then(|| sketch.texts.first().cloned())
                .flatten(),
            sketches: if storyboard {
                sketch.sketches.iter().map(|p| abs(p)).collect()
            } else {
                Vec::new()
            },
            texts: if storyboard {
                sketch.texts.clone()
            } else {
                Vec::new()
            },
            looping: storyboard.then_some(run.looping),
            robots: Some(sketch.robots),
            arena: sketch.arena.size.get(..2).map(|a| [a[0], a[1]]),
            d_min: Some(sketch.d_min),
            targets: name(sketch.targets.to_possible_value()),
            upright: Some(sketch.upright),
            sigma: sketch.sigma,
            graph: name(sketch.graph.to_possible_value()),
            law: name(sketch.law.to_possible_value()),
            agent_law: run.agents.agent_law.clone(),
            seed: Some(run.seed),
            initial: run.initial.as_deref().map(abs),
            mode: name(run.mode.to_possible_value()),
            hold: Some(run.hold),
            max_sim_time: Some(run.max_sim_time),
            respawn: Some(run.respawn),
            gains: Some(Gains {
                paper: Some(params.gain),
                guarded: Some(params.guarded_gain),
                displacement: Some(params.displacement_gain),
                max_speed: Some(params.max_speed),
            }),
            record: run.record.clone(),
            report: run.report.clone(),
            figure: run.figure.clone(),
            path: run.travel.path.as_deref().map(abs),
            speed: run.travel.path.as_ref().map(|_| run.travel.speed()),
            turn_with_path: run.travel.path.as_ref().map(|_| run.travel.turn_with_path),
            faults: self.faults.clone(),
        }
    }

    /// As TOML text (the recording's `scenario.toml`).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# not written as TOML: {e}\n"))
    }

    /// As JSON (the report's `scenario`).
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}

/// Reads a report for `--again`: its embedded scenario (without its
/// outputs) and its sketch's SHA-256.
pub fn from_report(path: &Path) -> anyhow::Result<(Scenario, String)> {
    let bytes = swarm_msgs::input::read_bounded(path, 64 << 20, "the report")?;
    let origin = path.display().to_string();
    let report: serde_json::Value = serde_json::from_slice(&bytes)
        .with_context(|| format!("the report {origin} is not JSON"))?;
    let value = report.get("scenario").filter(|v| !v.is_null()).ok_or_else(|| {
        anyhow::anyhow!(
            "the report {origin} embeds no scenario (it was written by `coordinator demo` or an \
             older version): repeat it with the flags it lists, or with --scenario FILE.toml"
        )
    })?;
    let mut scenario = Scenario::from_report(value, &origin)?;
    scenario.record = None;
    scenario.report = None;
    scenario.figure = None;
    let sha = report
        .get("sketch_sha256")
        .and_then(|v| v.as_str())
        .unwrap_or_default()
        .to_string();
    Ok((scenario, sha))
}

/// A scenario's value for a field the command line did not give
/// (`given` false): the field takes it when the scenario has one.
fn set<T>(field: &mut T, given: bool, value: Option<T>) {
    if !given && let Some(v) = value {
        *field = v;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_full_scenario_parses() {
        let s = Scenario::from_toml(
            r#"
sketch = "a.png"
text = "GT"
robots = 7
arena = [3.2, 2]
d_min = 0.35
targets = "strokes"
upright = true
graph = "delaunay"
law = "paper"
seed = 3
mode = "lockstep"
hold = 1
max_sim_time = 60
respawn = false
path = "wave.csv"
speed = 0.08
turn_with_path = true
[gains]
paper = 10
[[fault]]
at = 2.5
kill = [3, 7]
[[fault]]
at = 4
respawn = [3]
"#,
            "test",
        )
        .unwrap();
        assert_eq!(s.robots, Some(7));
        assert_eq!(s.arena, Some([3.2, 2.0]));
        assert_eq!(s.hold, Some(1.0));
        assert_eq!(s.faults.len(), 2);
        assert_eq!(s.faults[0].kill, vec![3, 7]);
        assert_eq!(s.faults[1].respawn, vec![3]);
        assert_eq!(s.gains.unwrap().paper, Some(10.0));
        assert_eq!(s.path.as_deref(), Some(Path::new("wave.csv")));
        assert_eq!((s.speed, s.turn_with_path), (Some(0.08), Some(true)));
        // TOML and JSON round trips give the same scenario.
        assert_eq!(Scenario::from_toml(&s.to_toml(), "again").unwrap(), s);
        assert_eq!(Scenario::from_report(&s.to_json(), "json").unwrap(), s);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named_with_their_line() {
        for (text, says) in [
            ("sketch = \"a.png\"\nrobts = 7\n", "robts"),
            ("sketch = \"a.png\"\nd_min = -1\n", "positive"),
            ("sketch = \"a.png\"\ngraph = \"star\"\n", "bounded-degree"),
            ("sketch = \"a.png\"\n[[fault]]\nat = 1\nkil = [2]\n", "kil"),
            ("sketch = \"a.png\"\nmax_sim_time = 0\n", "seconds"),
            ("sketch = \"a.png\"\nagent_law = \"nope\"\n", "rendezvous"),
            ("sketch = \"a.png\"\nspeed = 0.2\n", "at most 0.12 m/s"),
        ] {
            let e = Scenario::from_toml(text, "x.toml").unwrap_err().to_string();
            assert!(e.contains(says), "{text}: {e}");
            assert!(e.contains("line "), "{text}: {e}");
        }
    }

    #[test]
    fn faults_are_checked_against_the_swarm() {
        let s = Scenario::from_toml("[[fault]]\nat = 1\nkill = [9]\n", "x").unwrap();
        let e = s.check_faults(7, 60.0).unwrap_err().to_string();
        assert!(e.contains("kill = [9]") && e.contains("0 to 6"), "{e}");
        // Past the time limit: warned about, not refused (a shorter
        // --max-sim-time may cut a scenario short on purpose).
        let late = Scenario::from_toml("[[fault]]\nat = 90\nkill = [1]\n", "x").unwrap();
        assert!(late.check_faults(7, 60.0).is_ok());
    }

    #[test]
    fn a_storyboard_scenario_lists_its_frames_and_round_trips() {
        let s = Scenario::from_toml(
            "sketches = [\"a.png\", \"b.png\", \"c.png\"]\nhold = 2\nloop = true\n",
            "board.toml",
        )
        .unwrap();
        assert_eq!(s.sketches.len(), 3);
        assert_eq!(s.looping, Some(true));
        assert_eq!(s.hold, Some(2.0));
        assert_eq!(Scenario::from_toml(&s.to_toml(), "again").unwrap(), s);
        assert_eq!(Scenario::from_report(&s.to_json(), "json").unwrap(), s);
        let e = Scenario::from_toml("sketches = \"a.png\"\n", "x.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sketches") && e.contains("line "), "{e}");
    }

    #[test]
    fn line_of_finds_a_top_level_key() {
        assert_eq!(line_of("a = 1\n  sketch = \"x\"\n", "sketch"), Some(2));
        assert_eq!(line_of("sketches = 1\n", "sketch"), None);
    }
}
