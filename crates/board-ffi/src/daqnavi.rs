//! Advantech DAQNavi 4, ANSI-C interface (`bdaqctrl.h` with `_BDAQ_C_INTERFACE`): the one
//! exported symbol `AdxDaqNaviLibInitialize` returns the library's function tables, and the
//! header's `InstantAiCtrl_*` / `InstantAoCtrl_*` functions are calls through them. Only the
//! entries the DAQ bridge uses are declared: their table index and their C type.

use std::ffi::c_void;

/// `ErrorCode` (a C enum whose values go up to 0xE000FFFF).
pub type ErrorCode = u32;
pub const SUCCESS: ErrorCode = 0;
pub const ERROR_HANDLE_NOT_VALID: ErrorCode = 0xE000_0000;
pub const ERROR_PARAM_OUT_OF_RANGE: ErrorCode = 0xE000_0001;
pub const ERROR_PROP_VALUE_NOT_SPTED: ErrorCode = 0xE000_000E;
pub const ERROR_DEVICE_NOT_OPENED: ErrorCode = 0xE000_0014;
pub const ERROR_DEVICE_NOT_EXIST: ErrorCode = 0xE000_0015;
pub const ERROR_DEVICE_IO_TIME_OUT: ErrorCode = 0xE000_001C;

/// Whether an `ErrorCode` is a failure: 0xE... (0xA... are warnings).
pub fn is_error(code: ErrorCode) -> bool {
    code & 0xF000_0000 == 0xE000_0000
}

/// `Scenario`.
pub const SCE_INSTANT_AI: i32 = 1 << 0;
pub const SCE_INSTANT_AO: i32 = 1 << 3;
/// `AccessMode::ModeWrite`.
pub const MODE_WRITE: i32 = 1;
/// `MAX_DEVICE_DESC_LEN`.
pub const MAX_DEVICE_DESC_LEN: usize = 64;

/// `DeviceInformation` (wchar_t is 32 bit on Linux).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct DeviceInformation {
    pub device_number: i32,
    pub device_mode: i32,
    pub module_index: i32,
    pub description: [libc::wchar_t; MAX_DEVICE_DESC_LEN],
}

/// `DaqNaviLib`: version and the function tables (`DAQ_FN const *`).
#[repr(C)]
#[derive(Debug)]
pub struct DaqNaviLib {
    pub version: i32,
    pub revision: i32,
    pub global: *const *const c_void,
    pub base: *const *const c_void,
    pub ai: *const *const c_void,
    pub ao: *const *const c_void,
    pub dio: *const *const c_void,
    pub cntr: *const *const c_void,
}

/// The table entries used: the index in their table (`Global`, `Base`, `Ai`, `Ao`) as in
/// bdaqctrl.h, and the entry's C type in the comment.
pub mod index {
    /// Global: [`super::EnumToStringFn`].
    pub const GBL_ENUM_TO_STRING: usize = 3;
    /// Base: [`super::GetI32Fn`] on an `IArray *`.
    pub const BASE_ARRAY_GET_LENGTH: usize = 1;
    /// Base: [`super::GetItemFn`].
    pub const BASE_ARRAY_GET_ITEM: usize = 2;
    /// Base: [`super::DisposeFn`].
    pub const BASE_DISPOSE: usize = 84;
    /// Base: [`super::SelectFn`].
    pub const BASE_SET_SELECTED_DEVICE: usize = 86;
    /// Base: [`super::CreateFn`].
    pub const BASE_CREATE: usize = 91;
    /// Ai: [`super::SetRangeFn`] on an `AiChannel *`.
    pub const AI_CHANNEL_SET_VALUE_RANGE: usize = 8;
    /// Ai: [`super::GetI32Fn`] on an `AiFeatures *`.
    pub const AI_FEATURES_GET_RESOLUTION: usize = 22;
    /// Ai: [`super::GetPtrFn`].
    pub const AI_GET_FEATURES: usize = 58;
    /// Ai: [`super::GetPtrFn`].
    pub const AI_GET_CHANNELS: usize = 59;
    /// Ai: [`super::GetI32Fn`].
    pub const AI_GET_CHANNEL_COUNT: usize = 60;
    /// Ai: [`super::AnyFn`].
    pub const AI_READ_ANY: usize = 61;
    /// Ao: [`super::SetRangeFn`] on an `AoChannel *`.
    pub const AO_CHANNEL_SET_VALUE_RANGE: usize = 2;
    /// Ao: [`super::GetI32Fn`] on an `AoFeatures *`.
    pub const AO_FEATURES_GET_RESOLUTION: usize = 5;
    /// Ao: [`super::GetPtrFn`].
    pub const AO_GET_FEATURES: usize = 25;
    /// Ao: [`super::GetPtrFn`].
    pub const AO_GET_CHANNELS: usize = 26;
    /// Ao: [`super::GetI32Fn`].
    pub const AO_GET_CHANNEL_COUNT: usize = 27;
    /// Ao: [`super::AnyFn`].
    pub const AO_WRITE_ANY: usize = 32;
}

/// `DaqNaviLib const * AdxDaqNaviLibInitialize();`
pub type InitializeFn = unsafe extern "C" fn() -> *const DaqNaviLib;
/// `ErrorCode AdxEnumToString(wchar_t const *enumTypeName, int32 enumValue, int32 enumStringLength, wchar_t *enumString);`
pub type EnumToStringFn = unsafe extern "C" fn(*const libc::wchar_t, i32, i32, *mut libc::wchar_t) -> ErrorCode;
/// `DaqCtrlBase * DaqCtrlBase_Create(Scenario);`
pub type CreateFn = unsafe extern "C" fn(i32) -> *mut c_void;
/// `void DaqCtrlBase_Dispose(void *);`
pub type DisposeFn = unsafe extern "C" fn(*mut c_void);
/// `ErrorCode DaqCtrlBase_setSelectedDevice(void *, DeviceInformation const *);`
pub type SelectFn = unsafe extern "C" fn(*mut c_void, *const DeviceInformation) -> ErrorCode;
/// A getter returning an object (`getChannels`, `getFeatures`).
pub type GetPtrFn = unsafe extern "C" fn(*mut c_void) -> *mut c_void;
/// A getter returning an `int32` (`getChannelCount`, `getResolution`, `IArray_getLength`).
pub type GetI32Fn = unsafe extern "C" fn(*mut c_void) -> i32;
/// `void * IArray_getItem(IArray *, int32 index);`
pub type GetItemFn = unsafe extern "C" fn(*mut c_void, i32) -> *mut c_void;
/// `ErrorCode {Ai,Ao}Channel_setValueRange(void *, ValueRange);`
pub type SetRangeFn = unsafe extern "C" fn(*mut c_void, i32) -> ErrorCode;
/// `ErrorCode Instant{Ai,Ao}Ctrl_{Read,Write}Any(void *, int32 chStart, int32 chCount, void *dataRaw, double *dataScaled);`
pub type AnyFn = unsafe extern "C" fn(*mut c_void, i32, i32, *mut c_void, *mut f64) -> ErrorCode;

/// The header's wide strings (wchar_t, NUL-terminated).
pub fn to_wide(s: &str) -> Vec<libc::wchar_t> {
    s.chars().map(|c| c as libc::wchar_t).chain(std::iter::once(0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wide_strings_end_in_nul_and_warnings_are_no_errors() {
        assert_eq!(to_wide("Ab"), vec![65, 98, 0]);
        assert!(is_error(ERROR_DEVICE_NOT_EXIST) && !is_error(SUCCESS) && !is_error(0xA000_0001));
    }
}
