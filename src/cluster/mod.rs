//! Past one machine: Slurm job arrays of campaign shards and their merge.

pub mod slurm;
