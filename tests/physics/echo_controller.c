/* A test controller with the legacy Bladed DISCON interface (compiled by tests/physics/test_controller_bladed.py).
 *
 * Every call appends one line to "<avcOUTNAME>.echo": the call number, then avrSWAP records 1..130, 200 and
 * 1000..1018 ("%.9g"), then the input file name and the root name it received. Its demands depend on the
 * call number n (0 for the first call) and on the measured generator speed, so a test can tell which call
 * produced which output: pitch 0.1 + 0.01 n (blade 1, record 42), 0.2 + 0.01 n, 0.3 + 0.01 n (43, 44),
 * collective 0.05 + 0.01 n (45), torque 1000 (n + 1) + avrSWAP(20) (47), yaw rate 0.001 n (48), record 200
 * = n (a record ServoDyn never fills). The input file holds "mode abort T", "mode warn", "mode badgen" or
 * "mode normal".
 */
#include <stdio.h>
#include <string.h>

static int ncall = 0;
static char mode[32] = "normal";
static double abort_time = 0.0;

static void message(char *avcMSG, const float *avrSWAP, const char *text) {
    size_t size = (size_t)avrSWAP[48];
    if (size == 0) return;
    strncpy(avcMSG, text, size - 1);
    avcMSG[size - 1] = '\0';
}

void DISCON(float *avrSWAP, int *aviFAIL, const char *accINFILE, char *avcOUTNAME, char *avcMSG) {
    char path[4096];
    int status = (int)avrSWAP[0];
    if (status == 0) {
        FILE *in = fopen(accINFILE, "r");
        ncall = 0;
        if (in == NULL) {
            *aviFAIL = -1;
            message(avcMSG, avrSWAP, "echo controller: cannot open the input file");
            return;
        }
        if (fscanf(in, "mode %31s %lf", mode, &abort_time) < 1) strcpy(mode, "normal");
        fclose(in);
    }
    snprintf(path, sizeof path, "%s.echo", avcOUTNAME);
    FILE *out = fopen(path, status == 0 ? "w" : "a");
    if (out != NULL) {
        fprintf(out, "%d", ncall);
        for (int r = 1; r <= 130; r++) fprintf(out, " %.9g", avrSWAP[r - 1]);
        fprintf(out, " %.9g", avrSWAP[199]);
        for (int r = 1000; r <= 1018; r++) fprintf(out, " %.9g", avrSWAP[r - 1]);
        fprintf(out, " |%s|%s|\n", accINFILE, avcOUTNAME);
        fclose(out);
    }
    if (status < 0) return;
    avrSWAP[41] = 0.1f + 0.01f * ncall;
    avrSWAP[42] = 0.2f + 0.01f * ncall;
    avrSWAP[43] = 0.3f + 0.01f * ncall;
    avrSWAP[44] = 0.05f + 0.01f * ncall;
    avrSWAP[46] = 1000.0f * (ncall + 1) + avrSWAP[19];
    avrSWAP[47] = 0.001f * ncall;
    avrSWAP[34] = strcmp(mode, "badgen") == 0 ? 2.0f : 1.0f;
    avrSWAP[35] = 0.0f;
    avrSWAP[199] = (float)ncall;
    if (strcmp(mode, "abort") == 0 && avrSWAP[1] >= abort_time) {
        char text[128];
        snprintf(text, sizeof text, "echo controller: abort requested at t = %.3f s", avrSWAP[1]);
        message(avcMSG, avrSWAP, text);
        *aviFAIL = -1;
    } else if (strcmp(mode, "warn") == 0) {
        message(avcMSG, avrSWAP, "echo controller: just a warning");
        *aviFAIL = 1;
    }
    ncall++;
}
