//! Samples in as devices deliver them: each worn slot's format turns them into the model's world,
//! and its buffer keeps them on their timestamps.

use crate::sensors::resample::{SampleBuffer, WorldSample};
use crate::sensors::slot::{configuration_name, parse_configuration};
use crate::sensors::stream::StreamFormat;
use crate::sensors::{PerSlot, Slot};
use crate::{Error, Result};

#[derive(Debug)]
pub(super) struct Ingest {
    slots: Vec<Slot>,
    formats: PerSlot<StreamFormat>,
    buffers: PerSlot<SampleBuffer>,
    received: PerSlot<u64>,
}

impl Ingest {
    pub(super) fn new(slots: &str, formats: PerSlot<StreamFormat>) -> Result<Self> {
        Ok(Self { slots: parse_configuration(slots)?, formats, buffers: Default::default(), received: Default::default() })
    }

    pub(super) fn slots(&self) -> &[Slot] {
        &self.slots
    }

    pub(super) fn slots_name(&self) -> String {
        configuration_name(&self.slots)
    }

    pub(super) fn format(&self, slot: Slot) -> &StreamFormat {
        &self.formats[slot]
    }

    pub(super) fn buffer(&self, slot: Slot) -> &SampleBuffer {
        &self.buffers[slot]
    }

    /// One sample of a worn `slot` in its format; nothing is kept when it is refused.
    pub(super) fn push(&mut self, slot: Slot, time_ms: f64, acceleration: &[f32], orientation: &[f32]) -> Result<()> {
        if !self.slots.contains(&slot) {
            return Err(Error::Stream(format!("slot {} is not worn in this session ({})", slot.code(), self.slots_name())));
        }
        let in_slot = |e: Error| Error::Stream(format!("slot {}: {e}", slot.code()));
        let (acceleration, orientation) = self.formats[slot].convert(acceleration, orientation).map_err(in_slot)?;
        self.buffers[slot].push(WorldSample { time_ms, acceleration, orientation }).map_err(in_slot)?;
        self.received[slot] += 1;
        Ok(())
    }

    /// When every worn slot has a sample: the latest of their first samples.
    pub(super) fn common_start_ms(&self) -> Option<f64> {
        let firsts: Option<Vec<f64>> = self.slots.iter().map(|&s| self.buffers[s].first_time_ms()).collect();
        firsts.map(|f| f.into_iter().fold(f64::MIN, f64::max))
    }

    /// The newest sample of any worn slot.
    pub(super) fn newest_ms(&self) -> f64 {
        self.slots.iter().filter_map(|&s| self.buffers[s].last_time_ms()).fold(f64::MIN, f64::max)
    }

    pub(super) fn forget_before(&mut self, time_ms: f64) {
        for buffer in self.buffers.values_mut() {
            buffer.forget_before(time_ms);
        }
    }

    /// Samples received per worn slot, in the order of the slots.
    pub(super) fn received(&self) -> Vec<u64> {
        self.slots.iter().map(|&s| self.received[s]).collect()
    }

    /// Mean sample rate per worn slot over the samples kept, Hz.
    pub(super) fn rates_hz(&self) -> Vec<f64> {
        self.slots
            .iter()
            .map(|&s| {
                let buffer = &self.buffers[s];
                match (buffer.first_time_ms(), buffer.last_time_ms()) {
                    (Some(first), Some(last)) if last > first => (buffer.len() - 1) as f64 * 1000.0 / (last - first),
                    _ => 0.0,
                }
            })
            .collect()
    }

    pub(super) fn last_sample_ms(&self) -> Vec<Option<f64>> {
        self.slots.iter().map(|&s| self.buffers[s].last_time_ms()).collect()
    }
}
