/* The stand-in core: Serial over stdio, a virtual millisecond clock, and
 * main(), which reads all of standard input first (the bytes the board
 * would receive), then runs setup() and loop() for argv[1] virtual
 * milliseconds (default 1000), one millisecond per loop() call. */
#include "Arduino.h"

#include <stdio.h>
#include <stdlib.h>

StubSerial Serial;

static unsigned char rx_buf[4096];
static size_t rx_n, rx_pos;
static unsigned long now_ms;

void StubSerial::begin(unsigned long baud) { (void)baud; }
int StubSerial::available() { return (int)(rx_n - rx_pos); }
int StubSerial::read() { return rx_pos < rx_n ? rx_buf[rx_pos++] : -1; }
size_t StubSerial::write(uint8_t b) { return fputc(b, stdout) == EOF ? 0u : 1u; }
size_t StubSerial::write(const uint8_t *p, size_t n) { return fwrite(p, 1, n, stdout); }
size_t StubSerial::print(const char *s) { return (size_t)fprintf(stdout, "%s", s); }
size_t StubSerial::print(char c) { return write((uint8_t)c); }
size_t StubSerial::print(int v) { return (size_t)fprintf(stdout, "%d", v); }
size_t StubSerial::print(unsigned int v) { return (size_t)fprintf(stdout, "%u", v); }
size_t StubSerial::print(long v) { return (size_t)fprintf(stdout, "%ld", v); }
size_t StubSerial::print(unsigned long v) { return (size_t)fprintf(stdout, "%lu", v); }
size_t StubSerial::print(double v, int digits) { return (size_t)fprintf(stdout, "%.*f", digits, v); }
size_t StubSerial::println() { return print("\r\n"); } /* Arduino's line end */
size_t StubSerial::println(const char *s) { return print(s) + println(); }
size_t StubSerial::println(int v) { return print(v) + println(); }
size_t StubSerial::println(double v, int digits) { return print(v, digits) + println(); }

unsigned long millis(void) { return now_ms; }
void delay(unsigned long ms) { now_ms += ms; }

int main(int argc, char **argv)
{
    const unsigned long run_ms = argc > 1 ? strtoul(argv[1], NULL, 10) : 1000ul;
    rx_n = fread(rx_buf, 1, sizeof rx_buf, stdin);
    setup();
    for (now_ms = 0; now_ms < run_ms; ++now_ms) loop();
    return fflush(stdout) == 0 ? 0 : 1;
}
