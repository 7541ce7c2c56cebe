//! Sweeps: the thesis' grid of experiments, hands × models × latent sizes × KL weights, each
//! cell trained, evaluated and written to its own folder.
//!
//! Cells run in parallel on worker threads (each training on its own single thread). A cell
//! is finished once its `cell.json` says so; that file is written last and atomically, so a
//! sweep stopped at any point resumes by skipping finished cells, and re-runs failed or
//! half-done ones. A failing cell records its error and the sweep goes on.
//!
//! Charter: a sweep is a request ([`spec`]) made a plan ([`plan`]) and run cell by cell
//! ([`run`]) into a folder whose results ([`results`]), tables ([`tables`]) and report
//! ([`report`], its verdicts from [`compare`]) are written by this module alone (shards joined by [`merge`]), so the CLI,
//! the study and tests that start a sweep from the library produce the same folder. It uses
//! `model` and `eval`; it knows nothing of the CLI or the TUI. Invariant: a cell's key
//! ([`cell_key`]) changes whenever anything its result depends on changes, and only then.

pub mod across;
pub mod compare;
pub mod merge;
pub mod plan;
pub mod references;
pub mod report;
pub mod results;
pub mod run;
pub mod spec;
pub mod tables;
pub mod verdicts;

pub use merge::{merge_shards, MergeOptions, Merged};
pub use plan::{
    cell_folder, cell_key, cells, plan_record, planned_cells, read_plan, Cell, ModelSpec,
    PlanRecord, Shard, SweepPlan, NUMERICS_VERSION, PLAN_FILE,
};
pub use references::{read_references, reference_rows, ReferenceRow, REFERENCES_FILE};
pub use report::{figure_cells, figure_series, write_report};
pub use results::{
    finished, over_seeds, read_results, results_csv, CellResult, OverSeeds, SimulationTally,
    CELL_FILE,
};
pub use run::run;
pub use spec::{execute, SweepError, SweepObserver, SweepSpec};
pub use tables::{figure_csv, grid_of, hands_and_kls};
