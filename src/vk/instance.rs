//! The Vulkan instance, the optional validation layers (with synchronization
//! validation) and the debug-utils messenger that feeds a per-instance sink.

use crate::error::{Error, Result, VkContext};
use ash::{ext::debug_utils, vk};
use std::ffi::{c_void, CStr};
use std::sync::{Arc, Mutex};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// One message from the validation layers (or the loader) through the messenger.
#[derive(Clone, Debug)]
pub struct ValidationMessage {
    pub severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    pub id_name: String,
    pub text: String,
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{:?}] {}: {}", self.severity, self.id_name, self.text)
    }
}

/// Collects every warning and error the messenger receives for one instance.
#[derive(Default, Debug)]
pub struct ValidationSink {
    messages: Mutex<Vec<ValidationMessage>>,
    echo: bool,
}

impl ValidationSink {
    /// Removes and returns the messages gathered so far.
    pub fn take(&self) -> Vec<ValidationMessage> {
        std::mem::take(&mut *self.messages.lock().unwrap_or_else(|e| e.into_inner()))
    }

    /// Number of messages held now.
    pub fn len(&self) -> usize {
        self.messages.lock().map(|m| m.len()).unwrap_or(0)
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn push(&self, msg: ValidationMessage) {
        if self.echo {
            eprintln!("vulkan: {msg}");
        }
        if let Ok(mut m) = self.messages.lock() {
            m.push(msg);
        }
    }
}

unsafe extern "system" fn messenger_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user: *mut c_void,
) -> vk::Bool32 {
    if data.is_null() || user.is_null() {
        return vk::FALSE;
    }
    // SAFETY: `user` is the sink owned by the Instance, which destroys the
    // messenger before the sink; `data` is valid for the duration of the call.
    let sink = unsafe { &*(user as *const ValidationSink) };
    let data = unsafe { &*data };
    let text = |p: *const std::ffi::c_char| {
        if p.is_null() {
            String::new()
        } else {
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    sink.push(ValidationMessage {
        severity,
        id_name: text(data.p_message_id_name),
        text: text(data.p_message),
    });
    vk::FALSE
}

/// Options for [`Instance::new`].
#[derive(Clone, Copy, Debug, Default)]
pub struct InstanceOptions {
    /// Enable VK_LAYER_KHRONOS_validation with synchronization validation.
    pub validation: bool,
    /// Print each message to stderr as it arrives (the CLI); tests only collect.
    pub echo_messages: bool,
}

/// Owns the loader entry, the instance and the messenger.
pub struct Instance {
    pub entry: ash::Entry,
    pub raw: ash::Instance,
    pub validation: bool,
    debug_utils_enabled: bool,
    debug: Option<(debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    sink: Arc<ValidationSink>,
}

impl Instance {
    /// Loads Vulkan and creates an instance. With `validation`, a missing
    /// validation layer is an error (with the install hint), never a silent skip.
    pub fn new(options: InstanceOptions) -> Result<Arc<Instance>> {
        // SAFETY: loading the system Vulkan loader library.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| Error::NoLoader(e.to_string()))?;
        let layers = unsafe { entry.enumerate_instance_layer_properties() }
            .vk("vkEnumerateInstanceLayerProperties")?;
        let has_layer = |name: &CStr| {
            layers
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == name))
        };
        if options.validation && !has_layer(VALIDATION_LAYER) {
            return Err(Error::NoValidationLayer);
        }
        let extensions = unsafe { entry.enumerate_instance_extension_properties(None) }
            .vk("vkEnumerateInstanceExtensionProperties")?;
        let has_extension = |name: &CStr| {
            extensions
                .iter()
                .any(|e| e.extension_name_as_c_str().is_ok_and(|n| n == name))
        };
        let has_debug_utils = has_extension(debug_utils::NAME) || options.validation;
        // A loader that offers portability enumeration (the Vulkan SDK's on
        // macOS, with MoltenVK) lists portability drivers only when asked.
        let portability = has_extension(ash::khr::portability_enumeration::NAME);

        let app = vk::ApplicationInfo::default()
            .application_name(c"vkwave")
            .application_version(1)
            .engine_name(c"vkwave")
            .api_version(vk::API_VERSION_1_2);
        let mut layer_ptrs = Vec::new();
        let mut ext_ptrs = Vec::new();
        if has_debug_utils {
            ext_ptrs.push(debug_utils::NAME.as_ptr());
        }
        if portability {
            ext_ptrs.push(ash::khr::portability_enumeration::NAME.as_ptr());
        }
        if options.validation {
            layer_ptrs.push(VALIDATION_LAYER.as_ptr());
            ext_ptrs.push(ash::ext::validation_features::NAME.as_ptr());
        }
        let enabled_features = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut validation_features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enabled_features);
        let sink = Arc::new(ValidationSink {
            messages: Mutex::new(Vec::new()),
            echo: options.echo_messages,
        });
        let messenger_info = || {
            vk::DebugUtilsMessengerCreateInfoEXT::default()
                .message_severity(
                    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING
                        | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR,
                )
                .message_type(
                    vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                        | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                        | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
                )
                .pfn_user_callback(Some(messenger_callback))
                .user_data(Arc::as_ptr(&sink) as *mut c_void)
        };
        // One copy chained into instance creation (covers vkCreateInstance and
        // vkDestroyInstance), one for the messenger itself.
        let mut chained_messenger = messenger_info();
        let flags = if portability {
            vk::InstanceCreateFlags::ENUMERATE_PORTABILITY_KHR
        } else {
            vk::InstanceCreateFlags::empty()
        };
        let mut create_info = vk::InstanceCreateInfo::default()
            .flags(flags)
            .application_info(&app)
            .enabled_layer_names(&layer_ptrs)
            .enabled_extension_names(&ext_ptrs);
        if options.validation {
            // Chained so that instance creation and destruction are covered too.
            create_info = create_info
                .push_next(&mut validation_features)
                .push_next(&mut chained_messenger);
        }
        let raw = unsafe { entry.create_instance(&create_info, None) }.map_err(|result| {
            if result == vk::Result::ERROR_INCOMPATIBLE_DRIVER {
                Error::NoDevice
            } else {
                Error::Vk {
                    call: "vkCreateInstance",
                    result,
                }
            }
        })?;
        let debug = if has_debug_utils && options.validation {
            let loader = debug_utils::Instance::new(&entry, &raw);
            match unsafe { loader.create_debug_utils_messenger(&messenger_info(), None) } {
                Ok(m) => Some((loader, m)),
                Err(result) => {
                    unsafe { raw.destroy_instance(None) };
                    return Err(Error::Vk {
                        call: "vkCreateDebugUtilsMessengerEXT",
                        result,
                    });
                }
            }
        } else {
            None
        };
        Ok(Arc::new(Instance {
            entry,
            raw,
            validation: options.validation,
            debug_utils_enabled: has_debug_utils,
            debug,
            sink,
        }))
    }

    /// The messages the layers reported for this instance.
    pub fn sink(&self) -> &ValidationSink {
        &self.sink
    }

    /// Whether VK_EXT_debug_utils is on (debug labels and object names).
    pub fn has_debug_utils(&self) -> bool {
        self.debug_utils_enabled
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        unsafe {
            if let Some((loader, messenger)) = self.debug.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.raw.destroy_instance(None);
        }
    }
}
