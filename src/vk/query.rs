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

    /// Reads `count` timestamps (waits for availability) as pairs (begin,
    /// end) and returns each pair's span in ns.
    pub fn read_spans_ns(&self, count: u32) -> Result<Vec<f64>> {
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
            .chunks_exact(2)
            .map(|p| span_ticks(p[0], p[1], self.valid_mask) as f64 * self.period_ns)
            .collect())
    }
}

/// Ticks from `begin` to `end` on a counter of `mask`'s bits, which may
/// have wrapped once between them (Vulkan allows counters of 36 to 64
/// bits; a 36-bit one at 1 GHz wraps every 69 s, and a wrap inside a pass
/// gave it no time at all).
fn span_ticks(begin: u64, end: u64, mask: u64) -> u64 {
    (end & mask).wrapping_sub(begin & mask) & mask
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        unsafe { self.device.raw.destroy_query_pool(self.raw, None) };
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn spans_survive_a_wrap_of_a_narrow_counter() {
        let m36 = (1u64 << 36) - 1;
        assert_eq!(super::span_ticks(m36 - 99, 1, m36), 101);
        let m32 = (1u64 << 32) - 1;
        assert_eq!(super::span_ticks(10, 25, m32), 15);
        assert_eq!(super::span_ticks(m32 - 4, 5, m32), 10);
        // Bits above the counter's width are not part of it.
        assert_eq!(super::span_ticks(1 << 40 | 7, 9, m32), 2);
        assert_eq!(super::span_ticks(3, 1000, u64::MAX), 997);
    }
}
