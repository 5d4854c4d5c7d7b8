//! The `stoneweather` command line. Argument parsing and error reporting only:
//! the work is in `stoneweather::pipeline`.

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// Weathered stone for asset pipelines: reads a production mesh, builds slabs
/// around its surface, weathers procedural stone inside them, and writes
/// OpenVDB, USD, glTF, OBJ, PLY and EXR for other tools.
#[derive(Parser, Debug)]
#[command(name = "stoneweather", version, about, long_about = None)]
struct Cli {
    /// Log detail: error, warn, info, debug or trace (or RUST_LOG).
    #[arg(long, global = true, default_value = "warn")]
    log: String,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Describe a mesh file: counts, bounds, topology, units and up axis.
    Inspect {
        /// A mesh: .obj, .ply, .gltf, .glb, .usd, .usda, .usdc or .usdz.
        file: PathBuf,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run the whole pipeline, as far as it exists, on an embedded default mesh.
    Demo {
        /// Where to write the outputs.
        #[arg(long, default_value = "stoneweather-demo")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(&cli.log));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("stoneweather: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> Result<()> {
    match command {
        Command::Inspect { file, json } => {
            let mesh = stoneweather::io::read_mesh(&file)?;
            let report = stoneweather::pipeline::inspect::MeshReport::new(&mesh);
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!("{}\n{report}", file.display());
            }
        }
        Command::Demo { out } => {
            let summary = stoneweather::pipeline::demo::run(&out)?;
            println!("{summary}");
        }
    }
    Ok(())
}
