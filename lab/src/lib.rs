//! The lab: everything that makes and measures the models but never ships in the package.
//! [`data`] reads motion from disk (the Bandai split, any folder), [`baselines`] holds the models
//! Ego4o is compared with, [`train`] the training loops and their records, [`eval`] the metrics
//! and the reports of the evaluation protocol, [`bench`] the speed figures natively and in Node.
//! Every report is a struct that serialises to its JSON and renders its markdown ([`report`]).
//! [`render`] draws egocentric views of motion for the image token; [`linear`] solves the lab's
//! least-squares fits. [`fuzz`] mutates real files
//! through every parser. The binaries `train`, `eval`, `bench` and
//! `fuzz` parse arguments and call into here.

pub mod baselines;
pub mod bench;
pub mod data;
pub mod eval;
pub mod fuzz;
pub mod linear;
pub mod plot;
pub mod render;
pub mod report;
pub mod timing;
pub mod train;

/// What the lab's commands return: any failure (the library's, I/O, JSON, a message), boxed.
pub type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;
