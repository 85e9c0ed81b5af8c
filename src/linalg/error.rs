//! Why a linear-algebra call failed: a malformed input, a matrix that cannot be factorised, or a solve asked of a
//! solver that holds no factorisation.

/// A failure of the sparse linear algebra.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum LinalgError {
    /// The system has more unknowns than the 4-byte row indices of the matrix product hold.
    #[error("more than 2³² unknowns")]
    TooLarge,
    /// A fill-reducing order that is not a permutation of the unknowns it orders.
    #[error("{name} ordering of {len} entries is not a permutation of the {n} unknowns")]
    NotPermutation {
        /// Name of the candidate order.
        name: &'static str,
        /// Entries it has.
        len: usize,
        /// Unknowns it should order.
        n: usize,
    },
    /// A graph to order with a vertex weight count other than its vertex count.
    #[error("{weights} vertex weights for {vertices} vertices")]
    Weights {
        /// Weights given.
        weights: usize,
        /// Vertices of the graph.
        vertices: usize,
    },
    /// A graph edge METIS would misread.
    #[error("graph edge {from}–{to} is out of range, a self loop or one-sided")]
    BadEdge {
        /// Vertex whose adjacency list holds the edge.
        from: usize,
        /// The neighbour it names.
        to: usize,
    },
    /// A graph larger than METIS's 32-bit indices.
    #[error("graph too large for METIS's 32-bit indices")]
    GraphTooLarge,
    /// METIS_NodeND returned an error status.
    #[error("METIS_NodeND failed (status {0})")]
    Metis(i32),
    /// METIS returned an order with a negative entry.
    #[error("METIS returned a negative index")]
    MetisIndex,
    /// The symbolic analysis ran out of index range or memory (faer's message).
    #[error("symbolic analysis failed ({0})")]
    Analysis(String),
    /// The unpivoted LDLᵀ met an exact zero pivot.
    #[error("zero pivot at factor column {0}")]
    ZeroPivot(usize),
    /// The LDLᵀ factor has a non-finite entry (a pivot close to zero).
    #[error("non-finite factor")]
    NonFiniteFactor,
    /// The pivoting LU found the matrix singular (faer's message).
    #[error("singular tangent ({0})")]
    Singular(String),
    /// A solution with a non-finite entry.
    #[error("singular tangent (non-finite solution)")]
    NonFiniteSolution,
    /// The Schur complement of the multipliers (cavity pressures) is singular.
    #[error("singular cavity Schur complement")]
    SingularSchur,
    /// A solve with the last factorisation when there is none.
    #[error("no factorisation to reuse")]
    NoFactorisation,
}
