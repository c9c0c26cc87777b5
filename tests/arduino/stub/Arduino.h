/* A minimal stand-in for the Arduino core's Arduino.h: what the example
 * sketch uses (Serial with begin/available/read/print/println/write,
 * millis, delay) and the setup()/loop() entry points. Not the Arduino API
 * in full. On the host, Arduino.cpp's Serial reads standard input and
 * writes standard output, and millis() is a clock that loop() advances. */
#ifndef ECOMPASS_STUB_ARDUINO_H
#define ECOMPASS_STUB_ARDUINO_H

#include <stddef.h>
#include <stdint.h>

class StubSerial {
public:
    void begin(unsigned long baud);
    int available();
    int read();
    size_t write(uint8_t b);
    size_t write(const uint8_t *p, size_t n);
    size_t print(const char *s);
    size_t print(char c);
    size_t print(int v);
    size_t print(unsigned int v);
    size_t print(long v);
    size_t print(unsigned long v);
    size_t print(double v, int digits = 2);
    size_t println();
    size_t println(const char *s);
    size_t println(int v);
    size_t println(double v, int digits = 2);
};

extern StubSerial Serial;

unsigned long millis(void);
void delay(unsigned long ms);

void setup(void);
void loop(void);

#endif
