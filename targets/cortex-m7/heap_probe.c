/* Must NOT link: the firmware linker script refuses any heap function (test
 * firmware_refuses_heap). */
#include <stdlib.h>

int main(void) {
  void* p = malloc(16);
  free(p);
  return p == 0;
}
