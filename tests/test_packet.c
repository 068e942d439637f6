/* Packet header: byte layout worked by hand, round trips of every message
 * type, each field corrupted in turn, every single-bit flip, truncated and
 * damaged payloads, and silhouette payloads that decode to the wrong
 * length behind a valid header. */
#include "testutil.h"

#include <string.h>

#include "../src/codec/crc32c.h"
#include "../src/codec/silhouette.h"

static const uint8_t digits[9] = {'1', '2', '3', '4', '5', '6', '7', '8', '9'};

/* A valid status packet with payload "123456789". */
static hc_packet_header tp_status(uint8_t out[HC_PACKET_HEADER_SIZE]) {
  hc_packet_header h;
  hc_packet_header_init(&h, HC_MSG_STATUS, 3, 0, 0, 0, 0);
  assert_int_equal(hc_packet_encode(&h, digits, 9, out, NULL), HC_OK);
  return h;
}

static void test_layout_by_hand(void **state) {
  (void)state;
  hc_packet_header h;
  hc_packet_header_init(&h, HC_MSG_JPEG, 0x00A5, 0x1122334455667788ull,
                        0x0A0B0C0D0E0F1011ull, 1024, 768);
  uint8_t b[HC_PACKET_HEADER_SIZE];
  assert_int_equal(hc_packet_encode(&h, digits, 9, b, NULL), HC_OK);
  /* "HCPK", version 1, type 3 (JPEG), codec 2 (JPEG), camera 0xA5 low
   * byte first, no flags, payload length 9; u64s low byte first; 1024 =
   * 0x400, 768 = 0x300; CRC-32C("123456789") = 0xE3069283. */
  const uint8_t want[44] = {
      'H',  'C',  'P',  'K',  1,    0,    3,    2,    0xA5, 0x00, 0,
      0,    9,    0,    0,    0,    0x88, 0x77, 0x66, 0x55, 0x44, 0x33,
      0x22, 0x11, 0x11, 0x10, 0x0F, 0x0E, 0x0D, 0x0C, 0x0B, 0x0A, 0x00,
      0x04, 0,    0,    0x00, 0x03, 0,    0,    0x83, 0x92, 0x06, 0xE3};
  assert_memory_equal(b, want, sizeof want);
  uint32_t hcrc = hc_crc32c(0, b, 44);
  const uint8_t crc[4] = {(uint8_t)hcrc, (uint8_t)(hcrc >> 8),
                          (uint8_t)(hcrc >> 16), (uint8_t)(hcrc >> 24)};
  assert_memory_equal(b + 44, crc, 4);
  hc_packet_header got;
  hc_codec_reject why = HC_REJ_COUNT;
  assert_int_equal(hc_packet_parse(b, sizeof b, digits, 9, &got, &why), HC_OK);
  assert_int_equal(why, HC_REJ_NONE);
  assert_int_equal(got.camera, 0xA5);
  assert_true(got.sequence == 0x1122334455667788ull);
  assert_true(got.timestamp_ns == 0x0A0B0C0D0E0F1011ull);
  assert_int_equal(got.width, 1024);
  assert_int_equal(got.height, 768);
  assert_int_equal(got.payload_len, 9);
  assert_int_equal(got.payload_crc, 0xE3069283u);
}

/* A silhouette of each kind through encode, packet, parse and decode. */
static void test_silhouette_packets(void **state) {
  (void)state;
  hc_image m;
  assert_int_equal(hc_image_new(&m, 37, 23, 1), HC_OK);
  tu_rect(&m, 5, 3, 30, 20, HC_FG, 0, 0);
  tu_rect(&m, 10, 8, 15, 12, HC_BG, 0, 0);
  tu_rect(&m, 0, 20, 37, 23, HC_SHADOW, 0, 0);
  for (int t = HC_MSG_SILHOUETTE; t <= HC_MSG_SILHOUETTE_SHADOW; t++) {
    hc_sil_levels lv = t == HC_MSG_SILHOUETTE ? HC_SIL_BINARY : HC_SIL_SHADOW;
    uint8_t pay[1024], b[HC_PACKET_HEADER_SIZE];
    size_t len;
    assert_int_equal(hc_silhouette_encode(NULL, &m, lv, pay, sizeof pay, &len),
                     HC_OK);
    hc_packet_header h, got;
    hc_packet_header_init(&h, (hc_msg_type)t, 12, 77, 123456789, 37, 23);
    assert_int_equal(hc_packet_encode(&h, pay, len, b, NULL), HC_OK);
    assert_int_equal(hc_packet_parse(b, sizeof b, pay, len, &got, NULL), HC_OK);
    hc_image d = {0};
    hc_codec_reject why;
    assert_int_equal(hc_silhouette_decode_packet(NULL, &got, pay, &d, &why),
                     HC_OK);
    assert_int_equal(tu_count(&d, HC_SHADOW), t == HC_MSG_SILHOUETTE ? 0 : 111);
    assert_int_equal(tu_count(&d, HC_FG), 25 * 17 - 20);
    hc_image_release(&d);
  }
  hc_image_release(&m);
}

/* Re-serialises a header changed by fn (with a fresh header CRC, so that
 * the field check itself is reached) and expects reason r. */
static void tp_expect(const hc_packet_header *h, const void *pay, size_t len,
                      hc_codec_reject r) {
  uint8_t b[HC_PACKET_HEADER_SIZE];
  hc_packet_write(h, b);
  hc_packet_header got;
  memset(&got, 0xAB, sizeof got);
  hc_codec_reject why = HC_REJ_NONE;
  hc_status s = hc_packet_parse(b, sizeof b, pay, len, &got, &why);
  if (why != r)
    fail_msg("expected '%s', got '%s' (%s)", hc_codec_reject_name(r),
             hc_codec_reject_name(why), hc_last_error());
  assert_int_equal(s, hc_codec_reject_status(r));
  if (r != HC_REJ_NONE) {
    assert_non_null(strstr(hc_last_error(), hc_codec_reject_name(r)));
    assert_int_equal(got.version, 0xABAB); /* *out untouched */
  }
}

static void test_each_field(void **state) {
  (void)state;
  uint8_t b[HC_PACKET_HEADER_SIZE];
  const hc_packet_header ok = tp_status(b);
  tp_expect(&ok, digits, 9, HC_REJ_NONE);
  hc_packet_header h;
#define TP_FIELD(field, value, reason)                                         \
  do {                                                                         \
    h = ok;                                                                    \
    h.field = (value);                                                         \
    tp_expect(&h, digits, 9, reason);                                          \
  } while (0)
  TP_FIELD(version, 0, HC_REJ_VERSION);
  TP_FIELD(version, 2, HC_REJ_VERSION);
  TP_FIELD(type, 0, HC_REJ_TYPE);
  TP_FIELD(type, 5, HC_REJ_TYPE);
  TP_FIELD(type, 255, HC_REJ_TYPE);
  TP_FIELD(codec, 0, HC_REJ_CODEC);
  TP_FIELD(codec, 4, HC_REJ_CODEC);
  TP_FIELD(codec, HC_CODEC_JPEG, HC_REJ_TYPE_CODEC);
  TP_FIELD(type, HC_MSG_JPEG, HC_REJ_TYPE_CODEC); /* text codec on JPEG */
  TP_FIELD(flags, 1, HC_REJ_FLAGS);
  TP_FIELD(flags, 0x8000, HC_REJ_FLAGS);
  TP_FIELD(camera, HC_PACKET_MAX_CAMERAS, HC_REJ_CAMERA);
  TP_FIELD(camera, 0xFFFF, HC_REJ_CAMERA);
  TP_FIELD(camera, HC_PACKET_MAX_CAMERAS - 1, HC_REJ_NONE);
  TP_FIELD(width, 1, HC_REJ_WIDTH); /* a status message has no size */
  TP_FIELD(height, 1, HC_REJ_HEIGHT);
  TP_FIELD(payload_len, 0, HC_REJ_PAYLOAD_EMPTY);
  TP_FIELD(payload_len, HC_PACKET_MAX_STATUS + 1, HC_REJ_PAYLOAD_BOUND);
  TP_FIELD(payload_len, 10, HC_REJ_PAYLOAD_LENGTH);
  TP_FIELD(payload_len, 8, HC_REJ_PAYLOAD_LENGTH);
  TP_FIELD(payload_crc, 0xE3069283u ^ 1, HC_REJ_PAYLOAD_CRC);
  /* Sequence and timestamp take any value: only the header CRC guards
   * them, so here they are damaged without re-sealing. */
  hc_packet_header got;
  hc_codec_reject why;
  for (int off = 16; off < 32; off++) {
    uint8_t bad[HC_PACKET_HEADER_SIZE];
    memcpy(bad, b, sizeof bad);
    bad[off] ^= 0x10;
    assert_int_equal(hc_packet_parse(bad, sizeof bad, digits, 9, &got, &why),
                     HC_E_FORMAT);
    assert_int_equal(why, HC_REJ_HEADER_CRC);
  }
  /* Magic, and the header frame's own length. */
  b[2] = 'X';
  assert_int_equal(hc_packet_parse(b, sizeof b, digits, 9, &got, &why),
                   HC_E_FORMAT);
  assert_int_equal(why, HC_REJ_MAGIC);
  b[2] = 'P';
  assert_int_equal(hc_packet_parse(b, sizeof b - 1, digits, 9, &got, &why),
                   HC_E_SIZE);
  assert_int_equal(why, HC_REJ_HEADER_SIZE);
  assert_int_equal(hc_packet_parse(NULL, 0, digits, 9, &got, &why), HC_E_SIZE);
  assert_int_equal(why, HC_REJ_HEADER_SIZE);
  uint8_t longer[HC_PACKET_HEADER_SIZE + 1] = {0};
  memcpy(longer, b, sizeof b);
  assert_int_equal(
      hc_packet_parse(longer, sizeof longer, digits, 9, &got, &why), HC_E_SIZE);
  assert_int_equal(why, HC_REJ_HEADER_SIZE);
  assert_int_equal(hc_packet_parse(b, sizeof b, digits, 9, &got, &why), HC_OK);
#undef TP_FIELD
}

/* Image types: sizes 1..16384 per side; payload caps per type, and for a
 * silhouette the most any mask of its size can take. */
static void test_image_fields(void **state) {
  (void)state;
  uint8_t pay[64] = {0};
  hc_packet_header h, ok;
  hc_packet_header_init(&ok, HC_MSG_JPEG, 1, 5, 6, 640, 480);
  ok.payload_len = sizeof pay;
  ok.payload_crc = hc_crc32c(0, pay, sizeof pay);
  tp_expect(&ok, pay, sizeof pay, HC_REJ_NONE);
  const uint32_t bad_sides[] = {0, HC_IMAGE_MAX_SIDE + 1, 0xFFFFFFFFu};
  for (int k = 0; k < 3; k++) {
    h = ok;
    h.width = bad_sides[k];
    tp_expect(&h, pay, sizeof pay, HC_REJ_WIDTH);
    h = ok;
    h.height = bad_sides[k];
    tp_expect(&h, pay, sizeof pay, HC_REJ_HEIGHT);
  }
  h = ok;
  h.width = h.height = HC_IMAGE_MAX_SIDE;
  tp_expect(&h, pay, sizeof pay, HC_REJ_NONE);
  h = ok;
  h.payload_len = HC_PACKET_MAX_JPEG + 1;
  tp_expect(&h, pay, sizeof pay, HC_REJ_PAYLOAD_BOUND);
  /* A 1x1 silhouette: no valid payload exceeds hc_silhouette_bound. */
  hc_packet_header_init(&h, HC_MSG_SILHOUETTE, 1, 5, 6, 1, 1);
  h.payload_len = (uint32_t)hc_silhouette_bound(1, 1, HC_SIL_BINARY) + 1;
  tp_expect(&h, pay, sizeof pay, HC_REJ_PAYLOAD_BOUND);
  hc_packet_header_init(&h, HC_MSG_SILHOUETTE, 1, 5, 6, 4096, 4096);
  h.payload_len = HC_PACKET_MAX_SILHOUETTE + 1;
  tp_expect(&h, pay, sizeof pay, HC_REJ_PAYLOAD_BOUND);
  /* The encoder refuses what the receiver would. */
  hc_packet_header_init(&h, HC_MSG_SILHOUETTE, 300, 5, 6, 1, 1);
  uint8_t b[HC_PACKET_HEADER_SIZE];
  hc_codec_reject why;
  assert_int_equal(hc_packet_encode(&h, pay, 4, b, &why), HC_E_FORMAT);
  assert_int_equal(why, HC_REJ_CAMERA);
}

/* Every single-bit flip of the header is caught: magic and version have
 * their own reasons, any other bit breaks the header CRC. */
static void test_bit_flips(void **state) {
  (void)state;
  uint8_t b[HC_PACKET_HEADER_SIZE];
  tp_status(b);
  for (int bit = 0; bit < 8 * HC_PACKET_HEADER_SIZE; bit++) {
    uint8_t bad[HC_PACKET_HEADER_SIZE];
    memcpy(bad, b, sizeof bad);
    bad[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    hc_codec_reject why = HC_REJ_NONE;
    assert_int_not_equal(
        hc_packet_parse(bad, sizeof bad, digits, 9, NULL, &why), HC_OK);
    hc_codec_reject want = bit < 32   ? HC_REJ_MAGIC
                           : bit < 48 ? HC_REJ_VERSION
                                      : HC_REJ_HEADER_CRC;
    assert_int_equal(why, want);
  }
  /* And every flip of the payload. */
  for (int bit = 0; bit < 72; bit++) {
    uint8_t pay[9];
    memcpy(pay, digits, 9);
    pay[bit / 8] ^= (uint8_t)(1u << (bit % 8));
    hc_codec_reject why = HC_REJ_NONE;
    assert_int_equal(hc_packet_parse(b, sizeof b, pay, 9, NULL, &why),
                     HC_E_FORMAT);
    assert_int_equal(why, HC_REJ_PAYLOAD_CRC);
  }
}

static void test_truncated_payload(void **state) {
  (void)state;
  uint8_t b[HC_PACKET_HEADER_SIZE];
  tp_status(b);
  hc_codec_reject why;
  for (size_t n = 0; n < 9; n++) {
    assert_int_equal(hc_packet_parse(b, sizeof b, digits, n, NULL, &why),
                     HC_E_SIZE);
    assert_int_equal(why, HC_REJ_PAYLOAD_LENGTH);
  }
  assert_int_equal(hc_packet_parse(b, sizeof b, NULL, 9, NULL, &why),
                   HC_E_SIZE);
  assert_int_equal(why, HC_REJ_PAYLOAD_LENGTH);
}

/* A valid header (size, length, CRC) over a silhouette payload of another
 * size: the decoder catches the wrong decoded length. */
static void test_wrong_decoded_length(void **state) {
  (void)state;
  hc_image m;
  assert_int_equal(hc_image_new(&m, 40, 16, 1), HC_OK);
  tu_rect(&m, 30, 2, 40, 14, HC_FG, 0, 0); /* runs reach the right edge */
  uint8_t pay[512];
  size_t len;
  assert_int_equal(
      hc_silhouette_encode(NULL, &m, HC_SIL_BINARY, pay, sizeof pay, &len),
      HC_OK);
  const struct {
    uint32_t w, h;
    hc_codec_reject r;
  } cases[] = {{40, 17, HC_REJ_SHORT},
               {40, 15, HC_REJ_LONG},
               {39, 16, HC_REJ_RUN_BOUNDS}, /* row 40 wide in a 39 mask */
               {40, 16, HC_REJ_NONE}};
  for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
    hc_packet_header h, got;
    hc_packet_header_init(&h, HC_MSG_SILHOUETTE, 0, 1, 2, cases[k].w,
                          cases[k].h);
    uint8_t b[HC_PACKET_HEADER_SIZE];
    assert_int_equal(hc_packet_encode(&h, pay, len, b, NULL), HC_OK);
    assert_int_equal(hc_packet_parse(b, sizeof b, pay, len, &got, NULL), HC_OK);
    hc_image d = {0};
    hc_codec_reject why = HC_REJ_COUNT;
    hc_status s = hc_silhouette_decode_packet(NULL, &got, pay, &d, &why);
    assert_int_equal(why, cases[k].r);
    assert_int_equal(s, hc_codec_reject_status(cases[k].r));
    assert_true(cases[k].r == HC_REJ_NONE ? d.data != NULL : d.data == NULL);
    hc_image_release(&d);
  }
  /* A parsed JPEG header is no silhouette. */
  hc_packet_header j;
  hc_packet_header_init(&j, HC_MSG_JPEG, 0, 1, 2, 40, 16);
  j.payload_len = (uint32_t)len;
  hc_image d = {0};
  hc_codec_reject why;
  assert_int_equal(hc_silhouette_decode_packet(NULL, &j, pay, &d, &why),
                   HC_E_FORMAT);
  assert_int_equal(why, HC_REJ_TYPE);
  hc_image_release(&m);
}

static void test_reason_names(void **state) {
  (void)state;
  for (int a = 0; a < HC_REJ_COUNT; a++) {
    const char *na = hc_codec_reject_name((hc_codec_reject)a);
    assert_non_null(na);
    assert_true(strlen(na) > 0);
    assert_int_equal(hc_codec_reject_status((hc_codec_reject)a) == HC_OK,
                     a == HC_REJ_NONE);
    for (int b = 0; b < a; b++)
      assert_string_not_equal(na, hc_codec_reject_name((hc_codec_reject)b));
  }
  assert_string_equal(hc_codec_reject_name(HC_REJ_COUNT), "unknown reason");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_layout_by_hand),
      cmocka_unit_test(test_silhouette_packets),
      cmocka_unit_test(test_each_field),
      cmocka_unit_test(test_image_fields),
      cmocka_unit_test(test_bit_flips),
      cmocka_unit_test(test_truncated_payload),
      cmocka_unit_test(test_wrong_decoded_length),
      cmocka_unit_test(test_reason_names),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
