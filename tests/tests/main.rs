//! Whole-scenario tests of dao, built as one test binary (one compile and link for all of
//! them, instead of one per file): each module is one subject, named for it.

mod bounded_work;
mod closed_form;
mod ensemble;
mod ensemble_filter;
mod ensemble_mission;
mod generalizations;
mod gradient;
mod held_cells;
mod information_form;
mod mission_filter;
mod mission_replan;
mod mission_strategies;
mod paper_claims;
mod paper_size;
mod parallel;
mod planner;
mod readme;
mod scenario_paper;
mod scenario_proptest;
mod scenario_roundtrip;
mod swarm;
