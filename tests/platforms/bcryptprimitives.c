/* A stand-in for Windows' bcryptprimitives.dll under Wine 8, which lacks it:
 * Rust's standard library takes its random bytes from ProcessPrng there
 * (Windows 10 and later have it). Built only for the tests. */
#include <windows.h>
#include <ntsecapi.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!RtlGenRandom(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
