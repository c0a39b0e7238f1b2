//! Two- and three-view geometry on unit rays (SPEC 3).
