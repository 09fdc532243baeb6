//! Timestamp queries: a pool of begin/end pairs, one pair per named pass scope.

use crate::error::{Result, VkContext};
use crate::vk::Device;
use ash::vk;
use std::sync::Arc;

pub struct TimestampPool {
    device: Arc<Device>,
    pub raw: vk::QueryPool,
    pub capacity: u32,
    /// Nanoseconds per tick.
    pub period_ns: f64,
    valid_mask: u64,
}

impl TimestampPool {
    /// `None` when the queue family has no timestamp support.
    pub fn new(device: &Arc<Device>, capacity: u32) -> Result<Option<TimestampPool>> {
        let bits = device.info.timestamp_valid_bits;
        if bits == 0 {
            return Ok(None);
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        let raw = unsafe { device.raw.create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        let valid_mask = if bits >= 64 {
            u64::MAX
        } else {
            (1u64 << bits) - 1
        };
        Ok(Some(TimestampPool {
            device: Arc::clone(device),
            raw,
            capacity,
            period_ns: device.info.timestamp_period_ns as f64,
            valid_mask,
        }))
    }

    /// Reads `count` timestamps (waits for availability) and returns them in ns.
    pub fn read_ns(&self, count: u32) -> Result<Vec<f64>> {
        let mut data = vec![0u64; count as usize];
        if count > 0 {
            unsafe {
                self.device.raw.get_query_pool_results(
                    self.raw,
                    0,
                    &mut data,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
            }
            .vk("vkGetQueryPoolResults")?;
        }
        Ok(data
            .iter()
            .map(|&t| (t & self.valid_mask) as f64 * self.period_ns)
            .collect())
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        unsafe { self.device.raw.destroy_query_pool(self.raw, None) };
    }
}
