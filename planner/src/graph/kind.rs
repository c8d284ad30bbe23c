//! Which formation graph to build, and its parameters.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::GraphError;

/// Largest `n` for which [`GraphKind::Complete`] is built (66 edges, every
/// robot listening to 11 others); beyond it [`super::build`] returns
/// [`GraphError::CompleteTooLarge`] rather than silently switching kinds.
pub const COMPLETE_MAX_VERTICES: usize = 12;

/// The construction of the formation graph. Names (serde and [`FromStr`])
/// are kebab-case: `delaunay`, `delaunay-knn`, `complete`, `bounded-degree`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::ValueEnum))]
#[serde(rename_all = "kebab-case")]
pub enum GraphKind {
    /// The Delaunay triangulation of the targets: planar, rigid, but often
    /// stuck in wrong shapes under the distance law
    /// (docs/method.md#formation-graph-and-rigidity) and
    /// with unbounded degree (a centre point can touch every other).
    #[cfg_attr(
        feature = "clap",
        value(
            help = "The Delaunay triangulation: planar and rigid, but often stuck in wrong shapes, and a centre point may link to every other"
        )
    )]
    Delaunay,
    /// Delaunay plus each target's `knn_k` nearest neighbours: far fewer
    /// stuck formations than Delaunay alone for paper-sized swarms. The
    /// default of [`super::GraphParams`] (and of the sketch page); runs and
    /// trials default to [`GraphKind::BoundedDegree`]
    /// (`formation::FormationParams`).
    #[default]
    #[cfg_attr(
        feature = "clap",
        value(
            help = "Delaunay plus each target's nearest neighbours: far fewer stuck formations than Delaunay alone"
        )
    )]
    DelaunayKnn,
    /// Every pair (n <= [`COMPLETE_MAX_VERTICES`]): the most reliable for
    /// small swarms, does not scale.
    #[cfg_attr(
        feature = "clap",
        value(
            help = "Every pair of robots (at most 12 targets): the most reliable for small swarms, does not scale"
        )
    )]
    Complete,
    /// Local, rigid, every degree <= `max_degree`: for large swarms (see
    /// [`super::bounded`] for the construction).
    #[cfg_attr(
        feature = "clap",
        value(
            help = "Local and rigid, a few neighbours per robot: the default of run and trials, for swarms of any size"
        )
    )]
    BoundedDegree,
}

impl GraphKind {
    /// Every kind, in CLI order.
    pub const ALL: [GraphKind; 4] = [
        Self::Delaunay,
        Self::DelaunayKnn,
        Self::Complete,
        Self::BoundedDegree,
    ];

    /// The kebab-case name used by serde, the CLI and [`fmt::Display`].
    pub fn name(self) -> &'static str {
        match self {
            Self::Delaunay => "delaunay",
            Self::DelaunayKnn => "delaunay-knn",
            Self::Complete => "complete",
            Self::BoundedDegree => "bounded-degree",
        }
    }
}

impl fmt::Display for GraphKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An unknown graph kind name.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown graph kind \"{0}\": use one of delaunay, delaunay-knn, complete, bounded-degree")]
pub struct ParseGraphKindError(pub String);

impl FromStr for GraphKind {
    type Err = ParseGraphKindError;

    /// Accepts the kebab-case names, case-insensitively, with `_` for `-`;
    /// `bounded` is accepted for `bounded-degree`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let key = s.trim().to_ascii_lowercase().replace('_', "-");
        if key == "bounded" {
            return Ok(Self::BoundedDegree);
        }
        Self::ALL
            .into_iter()
            .find(|k| k.name() == key)
            .ok_or_else(|| ParseGraphKindError(s.to_string()))
    }
}

/// Parameters of [`super::build`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(default)]
pub struct GraphParams {
    /// The construction.
    pub kind: GraphKind,
    /// Nearest neighbours per target for `delaunay-knn` and the candidate
    /// set of `bounded-degree` (default 4; 0 means none).
    pub knn_k: usize,
    /// Degree cap of `bounded-degree` (default 8, at least 4).
    pub max_degree: usize,
}

impl Default for GraphParams {
    fn default() -> Self {
        Self {
            kind: GraphKind::default(),
            knn_k: 4,
            max_degree: 8,
        }
    }
}

impl GraphParams {
    /// Default parameters with the given kind.
    pub fn with_kind(kind: GraphKind) -> Self {
        Self {
            kind,
            ..Self::default()
        }
    }

    /// Rejects parameters no target set can satisfy.
    pub(crate) fn validate(&self) -> Result<(), GraphError> {
        // A minimally rigid graph has 2n - 3 edges, an average degree of
        // 4 - 6/n: a cap below 4 cannot hold for large n.
        if self.kind == GraphKind::BoundedDegree && self.max_degree < 4 {
            return Err(GraphError::InvalidParams(format!(
                "max_degree {} is too small: a rigid formation needs an average of almost 4 neighbours \
                 per robot; use at least 4 (8 is the default)",
                self.max_degree
            )));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_through_from_str_and_serde() {
        for kind in GraphKind::ALL {
            assert_eq!(kind.name().parse::<GraphKind>(), Ok(kind));
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(json, format!("\"{}\"", kind.name()));
            assert_eq!(serde_json::from_str::<GraphKind>(&json).unwrap(), kind);
        }
        assert_eq!(
            "Bounded_Degree".parse::<GraphKind>(),
            Ok(GraphKind::BoundedDegree)
        );
        assert_eq!("bounded".parse::<GraphKind>(), Ok(GraphKind::BoundedDegree));
    }

    #[test]
    fn unknown_name_lists_the_valid_ones() {
        let err = "triangles".parse::<GraphKind>().unwrap_err();
        assert!(err.to_string().contains("delaunay-knn"), "{err}");
    }

    #[test]
    fn params_default_and_partial_json() {
        let p: GraphParams = serde_json::from_str(r#"{"kind":"bounded-degree"}"#).unwrap();
        assert_eq!(
            p,
            GraphParams {
                kind: GraphKind::BoundedDegree,
                knn_k: 4,
                max_degree: 8
            }
        );
        let bad = GraphParams { max_degree: 3, ..p };
        assert!(matches!(bad.validate(), Err(GraphError::InvalidParams(_))));
    }
}
