/* CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), the checksum of
 * packet payloads and headers (DESIGN.md "Packet and transport"). */
#ifndef HC_CODEC_CRC32C_H
#define HC_CODEC_CRC32C_H

#include <stddef.h>
#include <stdint.h>

/* zlib-style chaining: start with crc = 0, pass the previous result to
 * continue. hc_crc32c(0, "123456789", 9) == 0xE3069283. Uses the SSE4.2
 * crc32 instruction when the CPU has it, slicing-by-8 tables otherwise. */
uint32_t hc_crc32c(uint32_t crc, const void *data, size_t len);

/* The portable slicing-by-8 path alone (tests compare the two paths). */
uint32_t hc_crc32c_sw(uint32_t crc, const void *data, size_t len);

#endif
