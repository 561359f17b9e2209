//! The web page, the npm package and the Sensor Logger relay over HTTP.
//!
//! `cargo run --release -p ego4o-server -- --addr 127.0.0.1:8080 --www www --pkg pkg`

use std::process::ExitCode;

use clap::Parser;
use ego4o_server::{ServerConfig, run};

#[tokio::main]
async fn main() -> ExitCode {
    let config = ServerConfig::parse();
    let addr = config.addr;
    match run(config).await {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("serve on {addr}: {error}");
            ExitCode::FAILURE
        }
    }
}
