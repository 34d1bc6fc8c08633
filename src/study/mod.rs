//! Convergence studies (`sphsolid study`): a scene rerun at a ladder of spacings
//! (`ladder`), quantities read from each level's outputs (`quantity`), Richardson
//! extrapolation and the grid convergence index per quantity and output time (`analysis`,
//! docs/theory.md §22), and the report: `study.csv`, `study.json`, `index.html` (`report`).

pub mod analysis;
pub mod ladder;
pub mod quantity;
