/* Arm semihosting (BKPT 0xAB on M-profile): text to the debugger's / QEMU's console and the
 * program's exit code. QEMU: -semihosting-config enable=on,target=native. */
#ifndef XD_CORTEX_M7_SEMIHOSTING_H
#define XD_CORTEX_M7_SEMIHOSTING_H

#ifdef __cplusplus
extern "C" {
#endif

void xd_semihost_write0(const char* text);                 /* SYS_WRITE0 */
void xd_semihost_exit(int code) __attribute__((noreturn)); /* SYS_EXIT_EXTENDED */

#ifdef __cplusplus
}
#endif

#endif
