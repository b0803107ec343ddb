/* The master's fmi2CallbackLogger. FMUs call it printf-style, which Rust cannot
 * define; it formats the message and hands the text to the Rust sink carried in
 * componentEnvironment. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

typedef void (*ftc_log_sink)(void *data, const char *instance, int status,
                             const char *category, const char *message);

struct ftc_log_environment {
    ftc_log_sink sink;
    void *data;
};

void ftc_master_logger(void *environment, const char *instance, int status,
                       const char *category, const char *format, ...) {
    struct ftc_log_environment *env = environment;
    if (env == NULL || env->sink == NULL) return;
    if (format == NULL) format = "";
    char stack[1024];
    va_list args, again;
    va_start(args, format);
    va_copy(again, args);
    int needed = vsnprintf(stack, sizeof stack, format, args);
    va_end(args);
    if (needed < 0) {
        env->sink(env->data, instance, status, category, format);
    } else if ((size_t)needed < sizeof stack) {
        env->sink(env->data, instance, status, category, stack);
    } else {
        char *heap = malloc((size_t)needed + 1);
        if (heap != NULL) {
            vsnprintf(heap, (size_t)needed + 1, format, again);
            env->sink(env->data, instance, status, category, heap);
            free(heap);
        } else {
            env->sink(env->data, instance, status, category, stack);
        }
    }
    va_end(again);
}
