//! The System Usability Scale (Brooke, 1996), as the paper's user study
//! scores it: ten statements answered on a 1-5 scale (1 = strongly
//! disagree, 5 = strongly agree), odd items worded positively, even items
//! negatively, and
//!
//! `SUS = 2.5 * ( sum_{i odd} (r_i - 1) + sum_{i even} (5 - r_i) )`
//!
//! on 0..=100. The paper reports a mean of 84.25 (SD 15.24, median 87.5,
//! range 35-100) over 20 participants, and its Table I gives the item
//! means; 68 is the usual "average usability" reference.

use serde::{Deserialize, Serialize};

/// The ten SUS statements, item 1 first.
pub const SUS_ITEMS: [&str; 10] = [
    "I think that I would like to use this system frequently.",
    "I found the system unnecessarily complex.",
    "I thought the system was easy to use.",
    "I think that I would need the support of a technical person to be able to use this system.",
    "I found the various functions in this system were well integrated.",
    "I thought there was too much inconsistency in this system.",
    "I would imagine that most people would learn to use this system very quickly.",
    "I found the system very cumbersome to use.",
    "I felt very confident using the system.",
    "I needed to learn a lot of things before I could get going with this system.",
];

/// The usual reference score for "average" usability.
pub const SUS_REFERENCE: f64 = 68.0;

/// Why a set of answers cannot be scored.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SusError {
    #[error("the questionnaire has {0} answers, but SUS has exactly 10 items: answer every item")]
    WrongCount(usize),
    #[error("item {item} was answered {value}, but every answer is on the 1-5 scale: pick 1 to 5")]
    OutOfRange { item: usize, value: f64 },
    /// An item left unanswered (sent as 0): named with its statement.
    #[error("statement {item} (\"{}\") has no answer yet: pick 1 to 5 for it", SUS_ITEMS[*item - 1])]
    Unanswered { item: usize },
}

/// The SUS score of one participant's ten whole-number answers (1..=5).
pub fn sus_score(answers: &[u8]) -> Result<f64, SusError> {
    let values: Vec<f64> = answers.iter().map(|&a| f64::from(a)).collect();
    if answers.len() == 10
        && let Some(i) = answers.iter().position(|&a| a == 0)
    {
        return Err(SusError::Unanswered { item: i + 1 });
    }
    if let Some(i) = answers.iter().position(|a| !(1..=5).contains(a)) {
        return Err(SusError::OutOfRange {
            item: i + 1,
            value: values[i],
        });
    }
    sus_of(&values)
}

/// The SUS formula over real-valued item scores in 1..=5: applied to the
/// item means of a group it gives the group's mean score (the formula is
/// linear), as with the paper's Table I.
pub fn sus_of(items: &[f64]) -> Result<f64, SusError> {
    if items.len() != 10 {
        return Err(SusError::WrongCount(items.len()));
    }
    let mut sum = 0.0;
    for (k, &r) in items.iter().enumerate() {
        if !(r.is_finite() && (1.0..=5.0).contains(&r)) {
            return Err(SusError::OutOfRange {
                item: k + 1,
                value: r,
            });
        }
        // Item k + 1: odd items (index 0, 2, ...) are the positive ones.
        sum += if k % 2 == 0 { r - 1.0 } else { 5.0 - r };
    }
    Ok(2.5 * sum)
}

/// Mean and sample standard deviation (n - 1 in the denominator; 0 for a
/// single value). `None` for no values.
pub fn mean_sd(values: &[f64]) -> Option<(f64, f64)> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() == 1 {
        return Some((mean, 0.0));
    }
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    Some((mean, var.sqrt()))
}

/// The median (mean of the middle two for an even count).
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    Some(if v.len().is_multiple_of(2) {
        (v[m - 1] + v[m]) / 2.0
    } else {
        v[m]
    })
}

/// What the paper reports about a group's SUS scores.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SusSummary {
    pub participants: usize,
    pub mean: f64,
    /// Sample standard deviation.
    pub sd: f64,
    pub median: f64,
    pub min: f64,
    pub max: f64,
    /// Scores strictly above [`SUS_REFERENCE`] (68).
    pub above_reference: usize,
}

/// Summarises scores; `None` when there are none.
pub fn summarize(scores: &[f64]) -> Option<SusSummary> {
    let (mean, sd) = mean_sd(scores)?;
    Some(SusSummary {
        participants: scores.len(),
        mean,
        sd,
        median: median(scores)?,
        min: scores.iter().copied().fold(f64::INFINITY, f64::min),
        max: scores.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        above_reference: scores.iter().filter(|&&s| s > SUS_REFERENCE).count(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table I of the paper: the mean answer to each item.
    const TABLE_I: [f64; 10] = [4.05, 1.65, 4.30, 1.95, 4.40, 1.55, 4.55, 1.50, 4.40, 1.35];

    #[test]
    fn the_papers_item_means_give_84_25() {
        let s = sus_of(&TABLE_I).unwrap();
        assert!((s - 84.25).abs() < 1e-9, "{s}");
    }

    #[test]
    fn extremes_and_the_neutral_answer() {
        assert_eq!(sus_score(&[5, 1, 5, 1, 5, 1, 5, 1, 5, 1]).unwrap(), 100.0);
        assert_eq!(sus_score(&[1, 5, 1, 5, 1, 5, 1, 5, 1, 5]).unwrap(), 0.0);
        assert_eq!(sus_score(&[3; 10]).unwrap(), 50.0);
        // Odd items count r - 1, even items 5 - r: one step on item 1 is
        // +2.5, one step up on item 2 is -2.5.
        assert_eq!(sus_score(&[4, 3, 3, 3, 3, 3, 3, 3, 3, 3]).unwrap(), 52.5);
        assert_eq!(sus_score(&[3, 4, 3, 3, 3, 3, 3, 3, 3, 3]).unwrap(), 47.5);
    }

    #[test]
    fn bad_answers_are_refused_in_plain_words() {
        assert_eq!(sus_score(&[3; 9]), Err(SusError::WrongCount(9)));
        let e = sus_score(&[3, 3, 7, 3, 3, 3, 3, 3, 3, 3]).unwrap_err();
        assert_eq!(
            e,
            SusError::OutOfRange {
                item: 3,
                value: 7.0
            }
        );
        assert!(e.to_string().contains("1-5 scale"), "{e}");
        // Unanswered (0) is named with its statement.
        let e = sus_score(&[3, 3, 3, 3, 3, 3, 3, 3, 3, 0]).unwrap_err();
        assert_eq!(e, SusError::Unanswered { item: 10 });
        assert_eq!(
            e.to_string(),
            "statement 10 (\"I needed to learn a lot of things before I could get going with this system.\") has no answer yet: pick 1 to 5 for it"
        );
        assert!(sus_score(&[6; 10]).is_err());
        let mut nan = [3.0; 10];
        nan[9] = f64::NAN;
        assert!(matches!(
            sus_of(&nan),
            Err(SusError::OutOfRange { item: 10, .. })
        ));
    }

    #[test]
    fn the_score_of_the_means_is_the_mean_of_the_scores() {
        let a = [5u8, 2, 4, 1, 5, 2, 5, 1, 4, 1];
        let b = [3u8, 3, 4, 2, 4, 1, 4, 2, 5, 2];
        let means: Vec<f64> = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (f64::from(*x) + f64::from(*y)) / 2.0)
            .collect();
        let direct = (sus_score(&a).unwrap() + sus_score(&b).unwrap()) / 2.0;
        assert!((sus_of(&means).unwrap() - direct).abs() < 1e-9);
    }

    #[test]
    fn summary_statistics() {
        let s = summarize(&[35.0, 70.0, 90.0, 100.0]).unwrap();
        assert_eq!(s.participants, 4);
        assert!((s.mean - 73.75).abs() < 1e-12);
        // Sample SD: deviations -38.75, -3.75, 16.25, 26.25.
        let var = (38.75f64.powi(2) + 3.75f64.powi(2) + 16.25f64.powi(2) + 26.25f64.powi(2)) / 3.0;
        assert!((s.sd - var.sqrt()).abs() < 1e-12);
        assert_eq!(s.median, 80.0);
        assert_eq!((s.min, s.max), (35.0, 100.0));
        assert_eq!(s.above_reference, 3);
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        // 68 itself is not above the reference.
        assert_eq!(summarize(&[68.0]).unwrap().above_reference, 0);
        assert_eq!(summarize(&[68.0]).unwrap().sd, 0.0);
        assert!(summarize(&[]).is_none());
    }
}
