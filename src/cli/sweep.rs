//! `hemospice sweep`. SKELETON: replaced by the owner of this subcommand.

use crate::error::Error;

#[derive(Debug, clap::Args)]
pub struct Args {}

pub fn execute(args: Args) -> Result<u8, Error> {
    let _ = args;
    Err(Error::Usage("'sweep' is not implemented yet".into()))
}
