/*
 * A minimal FMI 2.0 Co-Simulation host: loads an unpacked QuadFormation FMU with dlopen,
 * runs it for 1 s in 10 ms steps and prints uav1.z and mse.z at the end.
 *
 *   host <unpacked-fmu-dir>
 *
 * Built against fmi-headers/ (see run.sh). Exit status 0 only if every call returned fmi2OK.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int messages = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    va_list ap;
    (void)env;
    messages++;
    fprintf(stderr, "[%s] status %d %s: ", name, (int)status, category);
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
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

/* The value of attribute `attr` in the first element that contains `key`. */
static int attribute_after(const char *xml, const char *key, const char *attr, char *out,
                           size_t size) {
    const char *p = strstr(xml, key), *q, *end;
    char pattern[64];
    if (!p) return 0;
    snprintf(pattern, sizeof pattern, "%s=\"", attr);
    q = strstr(p, pattern);
    if (!q) return 0;
    q += strlen(pattern);
    end = strchr(q, '"');
    if (!end || (size_t)(end - q) >= size) return 0;
    memcpy(out, q, (size_t)(end - q));
    out[end - q] = '\0';
    return 1;
}

#define LOAD(name)                                                                        \
    name##TYPE *name;                                                                     \
    *(void **)(&name) = dlsym(lib, #name); /* the POSIX idiom for function symbols */     \
    if (!name) {                                                                          \
        fprintf(stderr, "missing %s\n", #name);                                           \
        return 2;                                                                         \
    }

#define CHECK(call)                                                                       \
    do {                                                                                  \
        fmi2Status s_ = (call);                                                           \
        if (s_ != fmi2OK) {                                                               \
            fprintf(stderr, "%s returned %d\n", #call, (int)s_);                          \
            return 3;                                                                     \
        }                                                                                 \
    } while (0)

int main(int argc, char **argv) {
    char path[4096], uri[4200], guid[64], vr_text[32];
    char *xml;
    void *lib;
    fmi2ValueReference vr[2];
    fmi2Real out[2];
    fmi2Component c;
    int n;
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};

    if (argc != 2) {
        fprintf(stderr, "usage: %s <unpacked-fmu-dir>\n", argv[0]);
        return 1;
    }
    snprintf(path, sizeof path, "%s/modelDescription.xml", argv[1]);
    xml = read_file(path);
    if (!xml || !attribute_after(xml, "<fmiModelDescription", "guid", guid, sizeof guid) ||
        !attribute_after(xml, "name=\"uav1.z\"", "valueReference", vr_text, sizeof vr_text)) {
        fprintf(stderr, "cannot read %s\n", path);
        return 1;
    }
    vr[0] = (fmi2ValueReference)strtoul(vr_text, NULL, 10);
    if (!attribute_after(xml, "name=\"mse.z\"", "valueReference", vr_text, sizeof vr_text))
        return 1;
    vr[1] = (fmi2ValueReference)strtoul(vr_text, NULL, 10);
    free(xml);

    snprintf(path, sizeof path, "%s/binaries/linux64/QuadFormation.so", argv[1]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    {
        LOAD(fmi2GetVersion)
        LOAD(fmi2GetTypesPlatform)
        LOAD(fmi2Instantiate)
        LOAD(fmi2SetupExperiment)
        LOAD(fmi2EnterInitializationMode)
        LOAD(fmi2ExitInitializationMode)
        LOAD(fmi2DoStep)
        LOAD(fmi2GetReal)
        LOAD(fmi2Terminate)
        LOAD(fmi2FreeInstance)
        if (strcmp(fmi2GetVersion(), fmi2Version) != 0 ||
            strcmp(fmi2GetTypesPlatform(), fmi2TypesPlatform) != 0) {
            fprintf(stderr, "version or platform mismatch\n");
            return 2;
        }
        snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
        c = fmi2Instantiate("c-host", fmi2CoSimulation, guid, uri, &callbacks, fmi2False,
                            fmi2False);
        if (!c) {
            fprintf(stderr, "fmi2Instantiate failed\n");
            return 3;
        }
        CHECK(fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0));
        CHECK(fmi2EnterInitializationMode(c));
        CHECK(fmi2ExitInitializationMode(c));
        for (n = 0; n < 100; n++) CHECK(fmi2DoStep(c, n * 0.01, 0.01, fmi2True));
        CHECK(fmi2GetReal(c, vr, 2, out));
        printf("uav1.z %.17g\nmse.z %.17g\n", out[0], out[1]);
        CHECK(fmi2Terminate(c));
        fmi2FreeInstance(c);
    }
    dlclose(lib);
    return messages == 0 ? 0 : 4;
}
