/*
 * Handles the FMU did not hand out, or no longer owns, are refused without being read
 * (design §10.1): freed, doubly freed and foreign instances, FMU states that are garbage,
 * freed or belong to another library, many instances alive at once. Meant to run under
 * valgrind memcheck (fmu/tests/c_handles.rs), which fails on any read of freed or foreign
 * memory and on any block left definitely lost.
 *
 *   handles <unpacked QuadPlant dir> <unpacked QuadFormation dir>
 *
 * Exit status 0 only if every call returned what it must; each mismatch is printed.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int failures = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    (void)message;
}

static char *read_file(const char *path) {
    FILE *f = fopen(path, "rb");
    char *buf;
    long n;
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    if (buf && fread(buf, 1, (size_t)n, f) != (size_t)n) {
        free(buf);
        buf = NULL;
    }
    if (buf) buf[n] = '\0';
    fclose(f);
    return buf;
}

/* The GUID of the unpacked FMU in `dir`. */
static int read_guid(const char *dir, char *out, size_t size) {
    char path[4096];
    char *xml, *p, *end;
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    xml = read_file(path);
    if (!xml) return 0;
    p = strstr(xml, "guid=\"");
    if (!p) {
        free(xml);
        return 0;
    }
    p += strlen("guid=\"");
    end = strchr(p, '"');
    if (!end || (size_t)(end - p) >= size) {
        free(xml);
        return 0;
    }
    memcpy(out, p, (size_t)(end - p));
    out[end - p] = '\0';
    free(xml);
    return 1;
}

/* The functions of one loaded FMU library. */
typedef struct {
    void *lib;
    char guid[64];
    char uri[4200];
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter_init;
    fmi2ExitInitializationModeTYPE *exit_init;
    fmi2DoStepTYPE *do_step;
    fmi2GetRealTYPE *get_real;
    fmi2ResetTYPE *reset;
    fmi2TerminateTYPE *terminate;
    fmi2SetDebugLoggingTYPE *set_debug_logging;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *state_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} Fmu;

#define LOAD(field, name)                                                                 \
    do {                                                                                  \
        *(void **)(&f->field) = dlsym(f->lib, #name); /* the POSIX idiom for functions */ \
        if (!f->field) {                                                                  \
            fprintf(stderr, "missing %s\n", #name);                                       \
            return 0;                                                                     \
        }                                                                                 \
    } while (0)

static int load(Fmu *f, const char *dir, const char *model) {
    char path[4096];
    if (!read_guid(dir, f->guid, sizeof f->guid)) {
        fprintf(stderr, "no GUID in %s\n", dir);
        return 0;
    }
    snprintf(f->uri, sizeof f->uri, "file://%s/resources", dir);
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 0;
    }
    LOAD(instantiate, fmi2Instantiate);
    LOAD(free_instance, fmi2FreeInstance);
    LOAD(setup, fmi2SetupExperiment);
    LOAD(enter_init, fmi2EnterInitializationMode);
    LOAD(exit_init, fmi2ExitInitializationMode);
    LOAD(do_step, fmi2DoStep);
    LOAD(get_real, fmi2GetReal);
    LOAD(reset, fmi2Reset);
    LOAD(terminate, fmi2Terminate);
    LOAD(set_debug_logging, fmi2SetDebugLogging);
    LOAD(get_state, fmi2GetFMUstate);
    LOAD(set_state, fmi2SetFMUstate);
    LOAD(free_state, fmi2FreeFMUstate);
    LOAD(state_size, fmi2SerializedFMUstateSize);
    LOAD(serialize, fmi2SerializeFMUstate);
    LOAD(deserialize, fmi2DeSerializeFMUstate);
    return 1;
}

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

#define EXPECT(expected, call)                                                            \
    do {                                                                                  \
        fmi2Status s_ = (call);                                                           \
        if (s_ != (expected)) {                                                           \
            fprintf(stderr, "line %d: %s returned %d, expected %d\n", __LINE__, #call,     \
                    (int)s_, (int)(expected));                                            \
            failures++;                                                                   \
        }                                                                                 \
    } while (0)

#define EXPECT_TRUE(cond)                                                                 \
    do {                                                                                  \
        if (!(cond)) {                                                                    \
            fprintf(stderr, "line %d: %s is false\n", __LINE__, #cond);                   \
            failures++;                                                                   \
        }                                                                                 \
    } while (0)

/* An instance that has taken one step. */
static fmi2Component running(Fmu *f, const char *name) {
    fmi2Component c = f->instantiate(name, fmi2CoSimulation, f->guid, f->uri, &callbacks,
                                     fmi2False, fmi2False);
    EXPECT_TRUE(c != NULL);
    if (!c) return NULL;
    EXPECT(fmi2OK, f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT(fmi2OK, f->enter_init(c));
    EXPECT(fmi2OK, f->exit_init(c));
    EXPECT(fmi2OK, f->do_step(c, 0.0, 0.01, fmi2True));
    return c;
}

/* What must be refused with any handle that is not a live instance of `f`. */
static void refused_as_instance(Fmu *f, fmi2Component bad) {
    fmi2ValueReference vr = 0;
    fmi2Real value = 0.0;
    fmi2FMUstate s = NULL;
    EXPECT(fmi2Error, f->do_step(bad, 0.0, 0.01, fmi2True));
    EXPECT(fmi2Error, f->get_real(bad, &vr, 1, &value));
    EXPECT(fmi2Error, f->reset(bad));
    EXPECT(fmi2Error, f->terminate(bad));
    EXPECT(fmi2Error, f->set_debug_logging(bad, fmi2True, 0, NULL));
    EXPECT(fmi2Error, f->get_state(bad, &s));
    EXPECT_TRUE(s == NULL);
    f->free_instance(bad); /* ignored */
}

/* What must be refused with any FMU state value that is not a live state of `f`. */
static void refused_as_state(Fmu *f, fmi2Component c, fmi2FMUstate bad) {
    fmi2FMUstate s = bad;
    size_t size = 0;
    char buf[64];
    EXPECT(fmi2Error, f->get_state(c, &s));
    EXPECT_TRUE(s == bad); /* not replaced: an unknown value is no state to update */
    EXPECT(fmi2Error, f->set_state(c, bad));
    EXPECT(fmi2Error, f->free_state(c, &s));
    EXPECT_TRUE(s == bad); /* an error, not a free */
    EXPECT(fmi2Error, f->state_size(c, bad, &size));
    EXPECT(fmi2Error, f->serialize(c, bad, buf, sizeof buf));
    /* The refusals left the instance in the Error state or as it was: reset works. */
    EXPECT(fmi2OK, f->reset(c));
    EXPECT(fmi2OK, f->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    EXPECT(fmi2OK, f->enter_init(c));
    EXPECT(fmi2OK, f->exit_init(c));
}

static void exercise(Fmu *f, Fmu *other) {
    enum { MANY = 6 };
    fmi2Component c, d, gone, many[MANY];
    fmi2FMUstate s = NULL, kept, made_by_gone = NULL, copy = NULL;
    unsigned char junk[256];
    char *bytes;
    size_t size = 0;
    void *heap;
    uintptr_t freed_block;
    int i;

    memset(junk, 0x5A, sizeof junk);
    c = running(f, "c");
    if (!c) return;

    /* Foreign instance handles: a buffer of ours, a small integer, a freed heap block. */
    refused_as_instance(f, (fmi2Component)junk);
    refused_as_instance(f, (fmi2Component)(uintptr_t)0x10);
    heap = malloc(256);
    freed_block = (uintptr_t)heap; /* only the address is kept */
    free(heap);
    refused_as_instance(f, (fmi2Component)freed_block);

    /* FMU states: get one, serialise it, load it back. */
    EXPECT(fmi2OK, f->get_state(c, &s));
    EXPECT_TRUE(s != NULL);
    EXPECT(fmi2OK, f->get_state(c, &s)); /* updates the same state */
    EXPECT(fmi2OK, f->state_size(c, s, &size));
    EXPECT_TRUE(size > 0);
    bytes = malloc(size);
    EXPECT(fmi2OK, f->serialize(c, s, bytes, size));
    EXPECT(fmi2OK, f->deserialize(c, bytes, size, &copy));
    EXPECT_TRUE(copy != NULL && copy != s);
    EXPECT(fmi2OK, f->set_state(c, copy));
    /* An initialised garbage value, a small integer, a freed heap block: no states. */
    refused_as_state(f, c, (fmi2FMUstate)junk);
    refused_as_state(f, c, (fmi2FMUstate)(uintptr_t)0x20);
    refused_as_state(f, c, (fmi2FMUstate)freed_block);
    /* NULL where a state is needed. */
    EXPECT(fmi2Error, f->set_state(c, NULL));
    EXPECT(fmi2Error, f->get_state(c, NULL));
    EXPECT(fmi2Error, f->state_size(c, NULL, &size));
    /* Freeing a NULL state is ignored, as the standard says. */
    kept = NULL;
    EXPECT(fmi2OK, f->free_state(c, &kept));
    /* A freed state is unknown from then on: no use, no second free. */
    kept = s;
    EXPECT(fmi2OK, f->free_state(c, &s));
    EXPECT_TRUE(s == NULL);
    EXPECT(fmi2Error, f->set_state(c, kept));
    EXPECT(fmi2OK, f->reset(c));
    EXPECT(fmi2Error, f->free_state(c, &kept));
    EXPECT(fmi2OK, f->reset(c));
    EXPECT(fmi2OK, f->free_state(c, &copy));

    /* A state of another library (the other FMU's binary) is no state of this one. */
    if (other) {
        fmi2Component o = running(other, "other");
        fmi2FMUstate os = NULL;
        if (o) {
            EXPECT(fmi2OK, other->get_state(o, &os));
            refused_as_state(f, c, os);
            /* Nor is the other library's instance an instance of this one. */
            refused_as_instance(f, o);
            EXPECT(fmi2OK, other->free_state(o, &os));
            other->free_instance(o);
        }
    }

    /* States die with the instance that made them. */
    d = running(f, "d");
    if (d) {
        EXPECT(fmi2OK, f->get_state(d, &made_by_gone));
        f->free_instance(d);
        refused_as_state(f, c, made_by_gone);
    }

    /* Many instances at once, freed out of order. */
    for (i = 0; i < MANY; i++) many[i] = running(f, "many");
    for (i = 0; i < MANY; i += 2) f->free_instance(many[i]);
    for (i = 1; i < MANY; i += 2) EXPECT(fmi2OK, f->do_step(many[i], 0.01, 0.01, fmi2True));
    for (i = 1; i < MANY; i += 2) f->free_instance(many[i]);

    /* A freed instance: refused, and freeing it again is ignored. */
    gone = c;
    f->free_instance(c);
    refused_as_instance(f, gone);
    f->free_instance(gone);
    /* A new instance does not inherit the freed handle. */
    c = running(f, "after");
    if (c) {
        EXPECT_TRUE(c != gone);
        refused_as_instance(f, gone);
        f->free_instance(c);
    }
    free(bytes);
}

int main(int argc, char **argv) {
    Fmu plant, formation;
    if (argc != 3) {
        fprintf(stderr, "usage: %s <QuadPlant dir> <QuadFormation dir>\n", argv[0]);
        return 1;
    }
    memset(&plant, 0, sizeof plant);
    memset(&formation, 0, sizeof formation);
    if (!load(&plant, argv[1], "QuadPlant") || !load(&formation, argv[2], "QuadFormation"))
        return 2;
    exercise(&plant, &formation);
    exercise(&formation, &plant);
    dlclose(plant.lib);
    dlclose(formation.lib);
    if (failures) {
        fprintf(stderr, "%d unexpected results\n", failures);
        return 3;
    }
    printf("all handles checked\n");
    return 0;
}
