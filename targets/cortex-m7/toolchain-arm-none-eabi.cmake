# CMake toolchain for the Cortex-M7 firmware: arm-none-eabi-gcc (Debian gcc-arm-none-eabi 12),
# hard-float FPv5 double-precision FPU (fpv5-d16, as on STM32H7 / the MPS2 AN500), Thumb-2,
# newlib-nano. Freestanding: nothing is tried as an executable at configure time.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_AR arm-none-eabi-ar)
set(CMAKE_RANLIB arm-none-eabi-ranlib)
set(CMAKE_SIZE arm-none-eabi-size CACHE FILEPATH "size tool of the firmware toolchain")

set(XD_CPU_FLAGS "-mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard")
set(CMAKE_C_FLAGS_INIT "${XD_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${XD_CPU_FLAGS} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti")
set(CMAKE_ASM_FLAGS_INIT "${XD_CPU_FLAGS}")
# newlib-nano for memcpy/memset/strlen; our own startup (no crt0) and linker script.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${XD_CPU_FLAGS} --specs=nano.specs -nostartfiles -Wl,--gc-sections")

# Headers and libraries of the target come from the toolchain; Eigen (header-only, host
# package) is found on the host.
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE BOTH)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
