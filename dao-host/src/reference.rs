//! Dense float64 reference of the paper's general matrix equations (being written).
