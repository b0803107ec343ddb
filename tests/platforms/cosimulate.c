/* A small FMI 2.0 co-simulation master in C, built for each platform the
 * FMUs carry a binary for and run there (natively, under Wine, under
 * qemu-user): it loads the FMUs' libraries, couples them in Jacobi order
 * (read every connected output, set every connected input, step every FMU)
 * and writes the recorded variables at every communication point.
 *
 * usage: cosimulate PLAN STEPS STEP_SIZE OUT.csv
 *
 * PLAN lists, one per line (UTF-8; the fields of an fmu line are separated
 * by tabs, since a library's path may hold spaces):
 *   fmu NAME LIBRARY GUID RESOURCE_URI
 *   real FMU VR VALUE            (set before initialization)
 *   integer FMU VR VALUE         (set before initialization)
 *   link FROM_FMU FROM_VR TO_FMU TO_VR
 *   record FMU VR */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE library_t;
static library_t open_library(const char *utf8_path) {
    wchar_t wide[4096];
    if (!MultiByteToWideChar(CP_UTF8, 0, utf8_path, -1, wide, 4096)) return NULL;
    return LoadLibraryW(wide);
}
static void *symbol(library_t library, const char *name) {
    return (void *)GetProcAddress(library, name);
}
#else
#include <dlfcn.h>
typedef void *library_t;
static library_t open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(library_t library, const char *name) { return dlsym(library, name); }
#endif

typedef void *component_t;
typedef unsigned int vr_t;
typedef int status_t;

typedef struct {
    void (*logger)(void *, const char *, status_t, const char *, const char *, ...);
    void *(*allocate)(size_t, size_t);
    void (*release)(void *);
    void *step_finished;
    void *environment;
} callbacks_t;

typedef component_t (*instantiate_t)(const char *, int, const char *, const char *,
                                     const callbacks_t *, int, int);
typedef status_t (*setup_t)(component_t, int, double, double, int, double);
typedef status_t (*simple_t)(component_t);
typedef status_t (*reals_t)(component_t, const vr_t *, size_t, double *);
typedef status_t (*set_reals_t)(component_t, const vr_t *, size_t, const double *);
typedef status_t (*set_integers_t)(component_t, const vr_t *, size_t, const int *);
typedef status_t (*do_step_t)(component_t, double, double, int);
typedef void (*free_t)(component_t);

typedef struct {
    char name[64];
    library_t library;
    component_t instance;
    setup_t setup;
    simple_t enter_initialization, exit_initialization, terminate;
    reals_t get_real;
    set_reals_t set_real;
    set_integers_t set_integer;
    do_step_t do_step;
    free_t free_instance;
} fmu_t;

typedef struct { int from, to; vr_t from_vr, to_vr; double value; } link_t;
typedef struct { int fmu; vr_t vr; } record_t;

#define MAX_FMUS 8
#define MAX_LINKS 256

static fmu_t fmus[MAX_FMUS];
static int fmu_count;
static link_t links[MAX_LINKS];
static int link_count;
static record_t records[MAX_LINKS];
static int record_count;

static void logger(void *environment, const char *instance, status_t status,
                   const char *category, const char *message, ...) {
    (void)environment;
    if (status == 0) return;
    va_list arguments;
    va_start(arguments, message);
    fprintf(stderr, "[%s %s %d] ", instance, category, status);
    vfprintf(stderr, message, arguments);
    fputc('\n', stderr);
    va_end(arguments);
}

static void fail(const char *what, const char *detail) {
    fprintf(stderr, "cosimulate: %s%s%s\n", what, detail ? ": " : "", detail ? detail : "");
    exit(1);
}

static int fmu_index(const char *name) {
    for (int i = 0; i < fmu_count; i++)
        if (strcmp(fmus[i].name, name) == 0) return i;
    fail("no FMU named", name);
    return -1;
}

static void *required(fmu_t *fmu, const char *name) {
    void *function = symbol(fmu->library, name);
    if (!function) fail("the library does not export", name);
    return function;
}

static void check(status_t status, const char *call, const fmu_t *fmu) {
    if (status > 1) {
        fprintf(stderr, "cosimulate: %s of %s returned %d\n", call, fmu->name, status);
        exit(1);
    }
}

static const callbacks_t callbacks = {logger, calloc, free, NULL, NULL};

static void load(char *line) {
    /* fmu NAME<TAB>LIBRARY<TAB>GUID<TAB>URI */
    char *fields[4];
    char *rest = line + 4;
    for (int i = 0; i < 4; i++) {
        fields[i] = rest;
        char *tab = strchr(rest, '\t');
        if (i < 3) {
            if (!tab) fail("an fmu line needs NAME, LIBRARY, GUID and URI separated by tabs", line);
            *tab = '\0';
            rest = tab + 1;
        }
    }
    if (fmu_count == MAX_FMUS) fail("too many FMUs", NULL);
    fmu_t *fmu = &fmus[fmu_count++];
    snprintf(fmu->name, sizeof fmu->name, "%s", fields[0]);
    fmu->library = open_library(fields[1]);
    if (!fmu->library) fail("cannot load", fields[1]);
    instantiate_t instantiate = (instantiate_t)required(fmu, "fmi2Instantiate");
    fmu->setup = (setup_t)required(fmu, "fmi2SetupExperiment");
    fmu->enter_initialization = (simple_t)required(fmu, "fmi2EnterInitializationMode");
    fmu->exit_initialization = (simple_t)required(fmu, "fmi2ExitInitializationMode");
    fmu->terminate = (simple_t)required(fmu, "fmi2Terminate");
    fmu->get_real = (reals_t)required(fmu, "fmi2GetReal");
    fmu->set_real = (set_reals_t)required(fmu, "fmi2SetReal");
    fmu->set_integer = (set_integers_t)required(fmu, "fmi2SetInteger");
    fmu->do_step = (do_step_t)required(fmu, "fmi2DoStep");
    fmu->free_instance = (free_t)required(fmu, "fmi2FreeInstance");
    fmu->instance = instantiate(fmu->name, 1, fields[2], fields[3], &callbacks, 0, 0);
    if (!fmu->instance) fail("fmi2Instantiate failed for", fmu->name);
}

static void read_plan(const char *path) {
    FILE *plan = fopen(path, "r");
    if (!plan) fail("cannot open the plan", path);
    char line[8192];
    while (fgets(line, sizeof line, plan)) {
        line[strcspn(line, "\r\n")] = '\0';
        char a[64], b[64];
        unsigned int x, y;
        double real;
        int integer;
        if (strncmp(line, "fmu ", 4) == 0) {
            load(line);
        } else if (sscanf(line, "real %63s %u %lf", a, &x, &real) == 3) {
            fmu_t *fmu = &fmus[fmu_index(a)];
            check(fmu->set_real(fmu->instance, &x, 1, &real), "fmi2SetReal", fmu);
        } else if (sscanf(line, "integer %63s %u %d", a, &x, &integer) == 3) {
            fmu_t *fmu = &fmus[fmu_index(a)];
            check(fmu->set_integer(fmu->instance, &x, 1, &integer), "fmi2SetInteger", fmu);
        } else if (sscanf(line, "link %63s %u %63s %u", a, &x, b, &y) == 4) {
            if (link_count == MAX_LINKS) fail("too many links", NULL);
            links[link_count++] = (link_t){fmu_index(a), fmu_index(b), x, y, 0.0};
        } else if (sscanf(line, "record %63s %u", a, &x) == 2) {
            if (record_count == MAX_LINKS) fail("too many records", NULL);
            records[record_count++] = (record_t){fmu_index(a), x};
        } else if (line[0] != '\0') {
            fail("a plan line this master does not know", line);
        }
    }
    fclose(plan);
}

static void write_records(FILE *out, double t) {
    fprintf(out, "%.17g", t);
    for (int i = 0; i < record_count; i++) {
        double value;
        check(fmus[records[i].fmu].get_real(fmus[records[i].fmu].instance, &records[i].vr, 1, &value),
              "fmi2GetReal", &fmus[records[i].fmu]);
        fprintf(out, ",%.17g", value);
    }
    fputc('\n', out);
}

/* Every connected output read, then every connected input set. */
static void exchange(void) {
    for (int i = 0; i < link_count; i++)
        check(fmus[links[i].from].get_real(fmus[links[i].from].instance, &links[i].from_vr, 1, &links[i].value),
              "fmi2GetReal", &fmus[links[i].from]);
    for (int i = 0; i < link_count; i++)
        check(fmus[links[i].to].set_real(fmus[links[i].to].instance, &links[i].to_vr, 1, &links[i].value),
              "fmi2SetReal", &fmus[links[i].to]);
}

int main(int argc, char **argv) {
    if (argc != 5) fail("usage: cosimulate PLAN STEPS STEP_SIZE OUT.csv", NULL);
    read_plan(argv[1]);
    long steps = strtol(argv[2], NULL, 10);
    double h = strtod(argv[3], NULL);
    FILE *out = fopen(argv[4], "w");
    if (!out) fail("cannot write", argv[4]);
    for (int i = 0; i < fmu_count; i++) {
        check(fmus[i].setup(fmus[i].instance, 0, 0.0, 0.0, 0, 0.0), "fmi2SetupExperiment", &fmus[i]);
        check(fmus[i].enter_initialization(fmus[i].instance), "fmi2EnterInitializationMode", &fmus[i]);
    }
    /* Twice: the trajectory's and the arm's start outputs reach the
     * controller, whose start output then reaches the arm. */
    exchange();
    exchange();
    for (int i = 0; i < fmu_count; i++)
        check(fmus[i].exit_initialization(fmus[i].instance), "fmi2ExitInitializationMode", &fmus[i]);
    for (long k = 0; k < steps; k++) {
        double t = (double)k * h;
        exchange();
        write_records(out, t);
        for (int i = 0; i < fmu_count; i++)
            check(fmus[i].do_step(fmus[i].instance, t, h, 1), "fmi2DoStep", &fmus[i]);
    }
    write_records(out, (double)steps * h);
    fclose(out);
    for (int i = 0; i < fmu_count; i++) {
        check(fmus[i].terminate(fmus[i].instance), "fmi2Terminate", &fmus[i]);
        fmus[i].free_instance(fmus[i].instance);
    }
    return 0;
}
