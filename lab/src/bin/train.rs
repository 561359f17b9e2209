//! Trains the models on the data sets of `lab/datasets.json` (the Bandai train split unless told).
//!
//! `cargo run --release -p ego4o-lab --bin train -- vqvae --variant part-aware`
//! `cargo run --release -p ego4o-lab --bin train -- encoder`
//! `cargo run --release -p ego4o-lab --bin train -- imuposer`
//! `cargo run --release -p ego4o-lab --bin train -- describe` (the motion embedding E_M, against SmolLM2)
//! `cargo run --release -p ego4o-lab --bin train -- half-precision` (f16 copies for the npm package)
//! `cargo run --release -p ego4o-lab --bin train -- image-addon` (the image encoder's add-on, from its .pth)
//! `cargo run --release -p ego4o-lab --bin train -- views --sheet runs/views` (the image token's rendered views, cached)

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand, ValueEnum};
use ego4o::capture::CodeSelection;
use ego4o::motion::normalise::StdScope;
use ego4o::prior::Variant;
use ego4o_lab::train::image_addon::{self, ImageAddonOptions};
use ego4o_lab::train::text_table::{self, TextTableOptions};
use ego4o_lab::train::runs::{self, DescribeOptions, EncoderLoss, ImageOptions, RealSensorOptions, RunOptions, TextOptions};

#[derive(Clone, Copy, ValueEnum)]
enum VariantArg {
    PartAware,
    Holistic,
}

#[derive(Clone, Copy, ValueEnum)]
enum StdScopeArg {
    PerDimension,
    PerGroup,
}

#[derive(Parser)]
struct Cli {
    #[command(subcommand)]
    model: Model,
}

/// The encoder's loss and how its codes reach the decoder.
#[derive(Args)]
struct EncoderLossArgs {
    /// Weight of the code classification.
    #[arg(long, default_value_t = 1.0)]
    classification_weight: f64,
    /// lambda: weight of the reconstruction against the code classification.
    #[arg(long, default_value_t = 0.5)]
    reconstruction_weight: f64,
    /// Extra weight on joint positions within the reconstruction.
    #[arg(long, default_value_t = 0.0)]
    position_weight: f64,
    #[arg(long, value_enum, default_value = "argmax")]
    selection: SelectionArg,
    /// Leave out the Gumbel noise (soft selection then trains the expected code exactly).
    #[arg(long)]
    no_gumbel_noise: bool,
    #[arg(long, default_value_t = 3e-4)]
    learning_rate: f64,
    /// Fine-tune the decoder with the encoder (codebooks stay frozen); the encoder's weight
    /// file then carries it.
    #[arg(long)]
    tune_decoder: bool,
    /// With `--init`: start the tuned decoder from the prior's decoder rather than the one the
    /// init file carries (a fine-tune against a retrained prior, whose codes have moved).
    #[arg(long)]
    decoder_from_prior: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum SelectionArg {
    Argmax,
    Expected,
}

#[derive(Subcommand)]
enum Model {
    /// The VQ-VAE motion prior (defaults: 6,000 steps, seed 7).
    Vqvae {
        #[arg(long, value_enum, default_value = "part-aware")]
        variant: VariantArg,
        /// A fresh normaliser's std: each dim its own, or one per feature group (HumanML3D's).
        #[arg(long, value_enum, default_value = "per-dimension")]
        std_scope: StdScopeArg,
        #[command(flatten)]
        run: RunOptions,
    },
    /// The sensor encoder, against the frozen part-aware VQ-VAE.
    Encoder {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        prior: PathBuf,
        #[command(flatten)]
        loss: EncoderLossArgs,
        #[command(flatten)]
        real: RealSensorOptions,
        #[command(flatten)]
        text: TextOptions,
        #[command(flatten)]
        image: ImageOptions,
        #[command(flatten)]
        run: RunOptions,
    },
    /// The IMUPoser-style baseline, on the encoder's windows (the prior gives the normaliser).
    Imuposer {
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        prior: PathBuf,
        #[command(flatten)]
        run: RunOptions,
    },
    /// The motion embedding E_M (stage 1: SmolLM2 frozen), from true motion codes to descriptions.
    Describe(DescribeOptions),
    /// The offline text table: word-piece vectors fitted so their mean matches MiniLM's feature
    /// of the training descriptions (for the npm package, which ships no MiniLM).
    TextTable(TextTableOptions),
    /// No training: f16 copies of a trained encoder and its VQ-VAE (`<name>.f16.bin`, with a
    /// `.json` naming the source), which the npm package embeds.
    HalfPrecision {
        #[arg(long, default_value = "weights/encoder-cpu.bin")]
        encoder: PathBuf,
        #[arg(long, default_value = "weights/vqvae-part_aware-cpu.bin")]
        prior: PathBuf,
        /// Copies the encoder alone (an add-on that decodes through the package's VQ-VAE).
        #[arg(long)]
        encoder_only: bool,
    },
    /// No training: EfficientNet-Lite0's ImageNet weights from their PyTorch `.pth` as the image
    /// encoder's add-on file (without the classifier), with a `.json` record beside it.
    ImageAddon(ImageAddonOptions),
    /// No training: renders and encodes the egocentric view of every train and validation window
    /// into the views cache, as `train encoder --image-fraction` reads them (resumable).
    Views {
        #[command(flatten)]
        run: RunOptions,
        #[command(flatten)]
        image: ImageOptions,
        /// Also write a PNG of views spread over each set into this folder.
        #[arg(long)]
        sheet: Option<PathBuf>,
        /// Views on each sheet.
        #[arg(long, default_value_t = 16)]
        sheet_views: usize,
    },
    /// No training: rewrites f32 weight files in the current layout (with the record's checksum),
    /// refusing if a value would change.
    Repack {
        #[arg(long)]
        prior: PathBuf,
        #[arg(long)]
        encoder: Option<PathBuf>,
        #[arg(long)]
        imuposer: Option<PathBuf>,
    },
}

impl From<EncoderLossArgs> for EncoderLoss {
    fn from(l: EncoderLossArgs) -> Self {
        let selection = match l.selection {
            SelectionArg::Argmax => CodeSelection::Argmax,
            SelectionArg::Expected => CodeSelection::Expected,
        };
        Self {
            classification_weight: l.classification_weight,
            reconstruction_weight: l.reconstruction_weight,
            position_weight: l.position_weight,
            selection,
            no_gumbel_noise: l.no_gumbel_noise,
            learning_rate: l.learning_rate,
            tune_decoder: l.tune_decoder,
            decoder_from_prior: l.decoder_from_prior,
        }
    }
}

fn main() -> ego4o_lab::Result<()> {
    let command = std::env::args().collect::<Vec<_>>().join(" ");
    match Cli::parse().model {
        Model::Vqvae { variant, std_scope, run } => {
            let variant = match variant {
                VariantArg::PartAware => Variant::PartAware,
                VariantArg::Holistic => Variant::Holistic,
            };
            let std_scope = match std_scope {
                StdScopeArg::PerDimension => StdScope::PerDimension,
                StdScopeArg::PerGroup => StdScope::PerGroup,
            };
            runs::train_vqvae(variant, std_scope, &run, &command)
        }
        Model::Encoder { prior, loss, real, text, image, run } => runs::train_encoder(&prior, &loss.into(), &real, &text, &image, &run, &command),
        Model::Imuposer { prior, run } => runs::train_imuposer(&prior, &run, &command),
        Model::Describe(options) => runs::train_describe(&options, &command),
        Model::TextTable(options) => text_table::train_text_table(&options, &command),
        Model::HalfPrecision { encoder, prior, encoder_only } => runs::half_precision(&encoder, &prior, encoder_only, &command),
        Model::ImageAddon(options) => image_addon::image_addon(&options, &command),
        Model::Views { run, image, sheet, sheet_views } => runs::render_views(&run, &image, sheet.as_deref(), sheet_views),
        Model::Repack { prior, encoder, imuposer } => runs::repack(&prior, encoder.as_deref(), imuposer.as_deref()),
    }
}
